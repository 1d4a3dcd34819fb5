"""Rig maps: which joint of a source skeleton plays each COCO-18 joint (plus the head, for face points).

A rig map is JSON (contracts/rigs/*.json, schema contracts/rig-map.schema.json; the browser's BVH import reads
the same files): ``joints`` maps ``neck``, ``head`` and the 12 limb joints, and may
map face joints (``nose``, ``right_eye``, ...) for rigs that have them; ``up`` names the up axis (``+y``,
``+z``, ...); ``face_offsets`` optionally overrides configs/data_face.json. Values are joint names (BVH) or
indices (array formats such as SMPL-22).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import jsonschema

from ..paths import CONTRACTS_DIR
from .coco import BODY_JOINTS, FACE_JOINTS

RIG_DIR = CONTRACTS_DIR / "rigs"
SCHEMA_PATH = CONTRACTS_DIR / "rig-map.schema.json"
LISTED_JOINTS = 60  # joints named in a "no rig map covers" message; End Sites are never listed
REQUIRED = BODY_JOINTS + ("head",)
OPTIONAL = FACE_JOINTS + ("right_toe", "left_toe")  # toes let checks.feet_point_forward run


class RigMapError(KeyError):
    """A skeleton that no rig map covers; the message lists the joints each map could not find."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


@dataclass(frozen=True)
class RigMap:
    name: str
    joints: dict[str, str | int]
    up: str = "+y"
    face_offsets: dict[str, list[float]] | None = None
    source: str = ""
    extra: dict = field(default_factory=dict)


def load_rig_map(path_or_name: str | Path) -> RigMap:
    """Load a map file, or a built-in map by name (``bandai``, ``cmu``, ``mixamo``, ``smpl22``)."""
    p = Path(path_or_name)
    if not p.suffix and not p.exists():
        p = RIG_DIR / f"{path_or_name}.json"
    try:
        spec = json.loads(p.read_text())
    except FileNotFoundError:
        raise ValueError(f"rig map {p} not found (built-in maps: {', '.join(sorted(q.stem for q in RIG_DIR.glob('*.json')))})") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"rig map {p} is not valid JSON: {exc}") from None
    if not isinstance(spec, dict) or not isinstance(spec.get("joints"), dict):
        raise ValueError(f"rig map {p} must be an object with a \"joints\" object")
    missing = [k for k in REQUIRED if k not in spec.get("joints", {})]
    if missing:
        raise ValueError(f"rig map {p} does not map: {', '.join(missing)}")
    unknown = [k for k in spec["joints"] if k not in REQUIRED + OPTIONAL]
    if unknown:
        raise ValueError(f"rig map {p} maps unknown keys: {', '.join(unknown)}")
    up = spec.get("up", "+y")
    if len(up) != 2 or up[0] not in "+-" or up[1] not in "xyz":
        raise ValueError(f"rig map {p}: bad up axis {up!r}")
    errors = sorted(_schema_validator().iter_errors(spec), key=lambda e: list(e.absolute_path))
    if errors:
        where = "/".join(str(k) for k in errors[0].absolute_path) or "the file"
        raise ValueError(f"rig map {p}: {where}: {errors[0].message} (schema: contracts/rig-map.schema.json)")
    return RigMap(
        name=spec.get("name", p.stem),
        joints=dict(spec["joints"]),
        up=up,
        face_offsets=spec.get("face_offsets"),
        source=str(p),
    )


@lru_cache(maxsize=1)
def _schema_validator() -> jsonschema.Draft7Validator:
    return jsonschema.Draft7Validator(json.loads(SCHEMA_PATH.read_text()))


def builtin_rig_maps(names_only: bool = True) -> list[RigMap]:
    """The maps in contracts/rigs. ``names_only``: leave out index-based maps (SMPL-22), which would match any
    skeleton with enough joints and so must never be picked by auto-detection."""
    maps = [load_rig_map(p) for p in sorted(RIG_DIR.glob("*.json"))]
    return [m for m in maps if not names_only or all(isinstance(v, str) for v in m.joints.values())]


def _bare(name: str) -> str:
    return name.rsplit(":", 1)[-1].lower()


def resolve(rig: RigMap, names: list[str]) -> tuple[dict[str, int], list[str]]:
    """Indices of the mapped joints in ``names`` and the list of mapped names not found.

    Exact names win; otherwise a case-insensitive match that ignores a ``namespace:`` prefix
    (``mixamorig1:LeftArm`` matches ``mixamorig:LeftArm``).
    """
    exact = {n: i for i, n in enumerate(names)}
    loose: dict[str, int] = {}
    for i, n in enumerate(names):
        loose.setdefault(_bare(n), i)
    found: dict[str, int] = {}
    missing: list[str] = []
    for key, target in rig.joints.items():
        optional = key in OPTIONAL
        if isinstance(target, int):
            if 0 <= target < len(names):
                found[key] = target
            elif not optional:
                missing.append(f"{key}=#{target}")
            continue
        idx = exact.get(target, loose.get(_bare(target)))
        if idx is None and key.endswith("_toe") and key.replace("_toe", "_ankle") in found:
            idx = exact.get(names[found[key.replace("_toe", "_ankle")]] + "_End")  # the foot's End Site
        if idx is None:
            if not optional:
                missing.append(target)
        else:
            found[key] = idx
    return found, missing


def choose_rig_map(names: list[str], maps: list[RigMap] | None = None,
                   end_sites: list[bool] | None = None) -> tuple[RigMap, dict[str, int]]:
    """The map that covers every required joint (with the most exact name matches, so 'mixamorig:LeftArm'
    picks the Mixamo map over CMU's 'LeftArm'); RigMapError listing what each map missed.

    ``end_sites``: per name, whether it is a BVH End Site (those are never listed in the message)."""
    maps = builtin_rig_maps() if maps is None else maps
    report, covering = [], []
    exact = set(names)
    for k, rig in enumerate(maps):
        found, missing = resolve(rig, names)
        if not missing:
            n_exact = sum(1 for v in rig.joints.values() if isinstance(v, str) and v in exact)
            # namespaced names ('mixamorig1:Hips') prefer maps written with a namespace
            n_ns = sum(1 for key, v in rig.joints.items()
                       if key in found and isinstance(v, str) and (":" in v) == (":" in names[found[key]]))
            covering.append((-n_exact, -n_ns, k, rig, found))
        else:
            report.append((len(missing), rig.name, missing))
    if covering:
        *_, rig, found = min(covering, key=lambda c: c[:3])
        return rig, found
    raise RigMapError(no_rig_map_message(names, report, end_sites))


def no_rig_map_message(names: list[str], report: list[tuple[int, str, list[str]]],
                       end_sites: list[bool] | None = None) -> str:
    """Closest map first with the required joints it lacks, then the file's own joints (no End Sites), so a
    rig map can be written from the message alone. The same skeleton always gives the same text, so a build
    can count clips by it."""
    report = sorted(report)
    n_required = len(REQUIRED)
    lines = [f"  {name}: missing {', '.join(miss)} ({n_required - n} of {n_required} required joints found)"
             for n, name, miss in report]
    joints = [n for i, n in enumerate(names) if not (end_sites[i] if end_sites is not None else n.endswith("_End"))]
    listed = ", ".join(joints[:LISTED_JOINTS]) + (f", ... (+{len(joints) - LISTED_JOINTS} more)" if len(joints) > LISTED_JOINTS else "")
    return ("no rig map covers this skeleton; closest first:\n" + "\n".join(lines)
            + f"\n  the file's {len(joints)} joints: {listed}"
            + "\nWrite a rig map for it (docs/dataset.md, Rig maps) and pass it with --rig-map FILE.")
