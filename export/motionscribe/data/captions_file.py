"""A captions file for your own clips: which captions, content and style each BVH file gets.

CSV with a header row, or JSON (a list of objects, or {"clips": [...]}), with the fields
    file      the BVH file: its name with or without .bvh ("jump_01", "Jump_01.BVH"), or its path inside the
              source ("jumps/jump_01.bvh", matched at the end of the path)
    captions  the clip's captions: a JSON list of strings, or one string with captions separated by "|"
    content   a content label ("jump"); with no captions, captions are made from its phrase bank
    style     a style label ("happy"), optional; it must have a phrase bank entry when captions are made
Each row needs a file and captions or a content. Every bad row is reported (file name and line or index),
and the build stops before converting anything.
"""
from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

FIELDS = ("file", "captions", "content", "style")


class CaptionsFileError(ValueError):
    """A captions file with bad rows; the message lists each one."""


@dataclass(frozen=True)
class ClipLabel:
    captions: tuple[str, ...]  # empty: made from the content's phrase bank
    content: str | None
    style: str | None
    where: str  # "captions.csv line 4", for messages


def _key(name: str) -> str:
    """A file reference without .bvh (any case), with forward slashes and no leading ./"""
    p = name.strip().replace("\\", "/")
    while p.startswith("./"):
        p = p[2:]
    return p[:-4] if p.lower().endswith(".bvh") else p


def _text(value: object, field: str) -> tuple[str | None, str | None]:
    if value is None or value == "":
        return None, None
    if not isinstance(value, str):
        return None, f'"{field}" must be a string, got {json.dumps(value)}'
    return value.strip() or None, None


def _row(raw: object, where: str) -> tuple[str | None, ClipLabel | None, list[str]]:
    if not isinstance(raw, dict):
        return None, None, [f"{where}: expected an object with {', '.join(FIELDS)}, got {json.dumps(raw)[:60]}"]
    problems = [f'{where}: unknown field "{k}" (fields: {", ".join(FIELDS)})' for k in raw if k not in FIELDS]
    file, err = _text(raw.get("file"), "file")
    if err:
        problems.append(f"{where}: {err}")
    elif file is None or not _key(file):
        problems.append(f'{where}: "file" is empty')
    content, err = _text(raw.get("content"), "content")
    if err:
        problems.append(f"{where}: {err}")
    style, err = _text(raw.get("style"), "style")
    if err:
        problems.append(f"{where}: {err}")
    caps = raw.get("captions")
    if caps is None or caps == "":
        caps = []
    elif isinstance(caps, str):
        caps = [c.strip() for c in caps.split("|")]
    if not isinstance(caps, list) or not all(isinstance(c, str) for c in caps):
        problems.append(f'{where}: "captions" must be a list of strings or one string split by "|"')
        caps = []
    elif any(not c.strip() for c in caps):
        problems.append(f'{where}: "captions" holds an empty caption')
    if not caps and content is None and not problems:
        problems.append(f'{where}: give "captions" or a "content" to make captions from')
    label = ClipLabel(tuple(c.strip() for c in caps), content, style, where)
    return (_key(file) if file else None), label, problems


def _rows(path: Path) -> tuple[list[tuple[object, str]], list[str]]:
    text = path.read_text(encoding="utf-8-sig")
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except ValueError as exc:
            raise CaptionsFileError(f"{path.name} is not valid JSON: {exc}") from None
        if isinstance(data, dict) and set(data) == {"clips"}:
            data = data["clips"]
        if not isinstance(data, list):
            raise CaptionsFileError(f'{path.name}: expected a list of rows or {{"clips": [...]}}')
        return [(row, f"{path.name} row {i}") for i, row in enumerate(data)], []
    if path.suffix.lower() != ".csv":
        raise CaptionsFileError(f"{path.name}: a captions file must be .csv or .json")
    reader = csv.DictReader(io.StringIO(text))
    if reader.fieldnames is None:
        raise CaptionsFileError(f"{path.name} is empty; its first line names the columns ({', '.join(FIELDS)})")
    header = [h.strip() for h in reader.fieldnames]
    if "file" not in header:
        raise CaptionsFileError(f'{path.name}: the header {",".join(header)} has no "file" column')
    problems = [f'{path.name} line 1: unknown column "{h}" (columns: {", ".join(FIELDS)})' for h in header if h not in FIELDS]
    rows = []
    for row in reader:
        cleaned = {k.strip(): v for k, v in row.items() if k is not None and k.strip() in FIELDS}
        if None in row:  # more cells than columns
            cleaned["(cells past the last column)"] = row[None]
        rows.append((cleaned, f"{path.name} line {reader.line_num}"))
    return rows, problems


def read_captions_file(path: str | Path) -> dict[str, ClipLabel]:
    """file key -> label. Raises CaptionsFileError naming every bad row."""
    path = Path(path)
    if not path.is_file():
        raise CaptionsFileError(f"captions file {path} not found")
    out: dict[str, ClipLabel] = {}
    rows, problems = _rows(path)
    for raw, where in rows:
        key, label, row_problems = _row(raw, where)
        problems += row_problems
        if key is None or row_problems:
            continue
        if key in out:
            problems.append(f'{where}: "{key}" is already given on {out[key].where}')
            continue
        out[key] = label
    if problems:
        raise CaptionsFileError(f"{path.name}: {len(problems)} bad row(s):\n  " + "\n  ".join(problems))
    return out


class LabelLookup:
    """Finds a BVH item's row: a row naming a path matches the end of the item's path, a bare name its stem."""

    def __init__(self, labels: dict[str, ClipLabel]):
        self.labels = labels
        self.used: set[str] = set()

    def find(self, item_path: str) -> ClipLabel | None:
        rel = _key(item_path)
        stem = PurePosixPath(rel).name
        for key in (rel, stem):
            if key in self.labels:
                self.used.add(key)
                return self.labels[key]
        for key, label in self.labels.items():
            if "/" in key and rel.endswith("/" + key):
                self.used.add(key)
                return label
        return None

    def unused(self) -> list[str]:
        return sorted(set(self.labels) - self.used)
