"""Rig maps: which joint of a source skeleton plays each COCO-18 joint (plus the head, for face points).

A rig map is JSON (see data/rigs/*.json): ``joints`` maps ``neck``, ``head`` and the 12 limb joints, and may
map face joints (``nose``, ``right_eye``, ...) for rigs that have them; ``up`` names the up axis (``+y``,
``+z``, ...); ``face_offsets`` optionally overrides configs/data_face.json. Values are joint names (BVH) or
indices (array formats such as SMPL-22).
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from .coco import BODY_JOINTS, FACE_JOINTS

RIG_DIR = Path(__file__).resolve().parent / "rigs"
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
    spec = json.loads(p.read_text())
    missing = [k for k in REQUIRED if k not in spec.get("joints", {})]
    if missing:
        raise ValueError(f"rig map {p} does not map: {', '.join(missing)}")
    unknown = [k for k in spec["joints"] if k not in REQUIRED + OPTIONAL]
    if unknown:
        raise ValueError(f"rig map {p} maps unknown keys: {', '.join(unknown)}")
    up = spec.get("up", "+y")
    if len(up) != 2 or up[0] not in "+-" or up[1] not in "xyz":
        raise ValueError(f"rig map {p}: bad up axis {up!r}")
    return RigMap(
        name=spec.get("name", p.stem),
        joints=dict(spec["joints"]),
        up=up,
        face_offsets=spec.get("face_offsets"),
        source=str(p),
    )


def builtin_rig_maps(names_only: bool = True) -> list[RigMap]:
    """The maps in data/rigs. ``names_only``: leave out index-based maps (SMPL-22), which would match any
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


def choose_rig_map(names: list[str], maps: list[RigMap] | None = None) -> tuple[RigMap, dict[str, int]]:
    """The map that covers every required joint (with the most exact name matches, so 'mixamorig:LeftArm'
    picks the Mixamo map over CMU's 'LeftArm'); RigMapError listing what each map missed."""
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
    report.sort()
    lines = [f"  {name}: missing {', '.join(miss)}" for _, name, miss in report]
    raise RigMapError(
        "no rig map covers this skeleton (joints: "
        + ", ".join(names[:40])
        + (", ..." if len(names) > 40 else "")
        + ").\n"
        + "\n".join(lines)
        + "\nPass your own map with --rig-map FILE (see export/motionscribe/data/rigs/*.json)."
    )
