// Runs the importers' property tests (tests/web/importers.fuzz.test.ts with fast-check, tests/python/test_importers_fuzz.py
// with Hypothesis) at fixed seeds and more runs than CI, and writes what they tried: export/results/fuzzing.json and
// the table docs/results/fuzzing.md. The counts are the tests' own (each property counts the inputs it ran); the
// failures found and fixed are the inputs in tests/fixtures/fuzz_regressions.json, which both tests replay.
// A property that fails stops the script before anything is written. `--table-only` rewrites the table from the
// committed results file (tests/web/fuzzTable.test.ts holds the committed table to it).
//   node scripts/fuzz-importers.mjs [--web-runs 2000] [--python-runs 1000] [--table-only]
import { execFileSync } from 'node:child_process';
import { mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { fuzzingTable } from './lib/fuzzing-table.mjs';

const arg = (name, fallback) => {
  const at = process.argv.indexOf(name);
  return at > 0 ? Number(process.argv[at + 1]) : fallback;
};
const WEB_RUNS = arg('--web-runs', 2000);
const PYTHON_RUNS = arg('--python-runs', 1000);
const RESULTS = 'export/results/fuzzing.json';
const TABLE = 'docs/results/fuzzing.md';

if (process.argv.includes('--table-only')) {
  const committed = JSON.parse(readFileSync(RESULTS, 'utf8'));
  writeFileSync(TABLE, fuzzingTable(committed, JSON.parse(readFileSync('tests/fixtures/fuzz_regressions.json', 'utf8'))));
  process.exit(0);
}
const out = mkdtempSync(path.join(tmpdir(), 'motionscribe-fuzz-'));
const run = (command, args, options) => execFileSync(command, args, { stdio: 'inherit', ...options });
try {
  run('npx', ['vitest', 'run', 'tests/web/importers.fuzz.test.ts'], { env: { ...process.env, FUZZ_RUNS: String(WEB_RUNS), FUZZ_OUT: out } });
  run('uv', ['run', 'pytest', '../tests/python/test_importers_fuzz.py', '-q'],
    { cwd: 'export', env: { ...process.env, FUZZ_RUNS: String(PYTHON_RUNS), FUZZ_OUT: out } });
  const web = JSON.parse(readFileSync(path.join(out, 'web.json'), 'utf8'));
  const python = JSON.parse(readFileSync(path.join(out, 'python.json'), 'utf8'));
  const regressions = JSON.parse(readFileSync('tests/fixtures/fuzz_regressions.json', 'utf8'));

  // One row per importer: its fuzzed inputs, and the replayed regressions kept apart (they are chosen, not drawn).
  const MODULES = {
    browser: {
      'motion JSON': 'web/app/motionFile.ts', 'clip JSON': 'web/app/motionFile.ts',
      'OpenPose JSON': 'web/import/keypoints.ts via motionFile.ts', 'ControlNet JSON': 'web/import/keypoints.ts via motionFile.ts',
      'ComfyUI JSON': 'web/import/keypoints.ts via motionFile.ts', zip: 'web/app/motionFile.ts (fflate)',
      BVH: 'web/import/bvh.ts via motionFile.ts', 'huge inputs': 'web/app/motionFile.ts, every format',
      'kept form': 'web/app/settings.ts readDraft (sessionStorage)',
    },
    python: { BVH: 'export/motionscribe/data/bvh.py', 'BVH (huge)': 'export/motionscribe/data/bvh.py' },
  };
  const rows = [];
  for (const [side, counts, library, found] of [
    ['browser', web.importers, 'fast-check', regressions.web], ['python', python.importers, 'Hypothesis', regressions.python],
  ]) {
    for (const [importer, c] of Object.entries(counts)) {
      if (importer.endsWith(' (regressions)')) continue;
      const fixed = found.filter((r) => r.importer === importer);
      const replayed = counts[`${importer} (regressions)`];
      rows.push({
        side, importer, module: MODULES[side][importer] ?? '', library, inputs: c.inputs, accepted: c.accepted, refused: c.refused,
        failures_found_and_fixed: fixed.length, found: fixed.map((r) => r.name), regressions_replayed: replayed?.inputs ?? 0,
      });
    }
  }
  const commit = execFileSync('git', ['rev-parse', '--short', 'HEAD']).toString().trim();
  const result = {
    measured_at: new Date().toISOString(), commit, command: `node scripts/fuzz-importers.mjs --web-runs ${WEB_RUNS} --python-runs ${PYTHON_RUNS}`,
    web: { library: 'fast-check 4.11.0', seed: web.seed, runs_per_property: web.runs_per_property },
    python: { library: 'Hypothesis 6.173.3 (derandomize=True)', runs_per_property: python.runs_per_property },
    rule: 'an importer returns a playable motion (whole frames, coordinates finite or missing, one joint at least, 0 < fps <= 1000; BVH: finite channels, offsets and forward kinematics) or throws its typed error (MotionFileError, BvhError) with a message of at most 600 (browser) / 300 (Python) characters; any other exception fails',
    totals: {
      inputs: rows.reduce((s, r) => s + r.inputs, 0), failures_found_and_fixed: rows.reduce((s, r) => s + r.failures_found_and_fixed, 0),
      failing_now: 0,
    },
    rows,
  };
  writeFileSync(RESULTS, `${JSON.stringify(result, null, 1)}\n`);

  writeFileSync(TABLE, fuzzingTable(result, regressions));
  console.log(`wrote ${RESULTS} and ${TABLE}: ${result.totals.inputs} inputs, ${result.totals.failures_found_and_fixed} failures found and fixed`);
} finally {
  rmSync(out, { recursive: true, force: true });
}
