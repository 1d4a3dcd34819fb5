#!/usr/bin/env bash
# Installs everything the tests need on a fresh Debian machine (Node 20 and Python 3.11 present),
# then runs every suite: Vitest, pytest, Playwright. CI runs exactly this (see .ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n== %s\n' "$*"; }

step "Debian Chromium (Playwright cannot download its own browser here)"
if ! command -v chromium >/dev/null 2>&1; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO="sudo"
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q chromium
fi

step "npm packages"
npm ci --no-audit --no-fund

step "Python environment (uv, locked)"
if ! command -v uv >/dev/null 2>&1; then
  python3 -m pip install -q uv==0.13.8 2>/dev/null || python3 -m pip install -q --break-system-packages uv==0.13.8
  export PATH="$HOME/.local/bin:$PATH"
fi
(cd export && uv sync --frozen)

step "Vitest"
npx vitest run

step "pytest"
(cd export && uv run --frozen pytest ../tests/python -q)

step "Playwright"
npx playwright test
