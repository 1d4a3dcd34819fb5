"""BVH reader and forward kinematics (vectorised over frames), and the step from a rig to COCO-18 in 3D.

Conventions (the ones Blender's importer and most tools use):
- ``CHANNELS`` lists Euler rotations in the order they are multiplied: ``Zrotation Xrotation Yrotation``
  means ``R = Rz @ Rx @ Ry``, applied to column vectors, so a child's world rotation is
  ``R_parent_world @ R_local``.
- A joint's local translation is its ``OFFSET``; a position channel, where the joint has one, *replaces*
  the offset on that axis (BVH exporters that animate every joint, like the Bandai rig, write the bone
  length into the position channels; for a root with ``OFFSET 0 0 0`` replace and add agree).
- ``End Site`` blocks become extra joints named ``<parent>_End`` without channels.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

_AXES = {"X": 0, "Y": 1, "Z": 2}
# Seconds per frame a BVH may give: 10 kHz down to one frame a minute (capture runs at 30-240 fps).
MIN_FRAME_TIME, MAX_FRAME_TIME = 1e-4, 60.0
# Largest offset or channel value read: 10,000 km in centimetres, far past any capture; forward kinematics sums
# these along a chain, and values near the float64 limit overflow there.
MAX_MAGNITUDE = 1e9


class BvhError(ValueError):
    pass


@dataclass
class Skeleton:
    names: list[str]
    parents: np.ndarray  # int64 [J], -1 for roots
    offsets: np.ndarray  # float64 [J, 3]
    channels: list[list[str]]  # per joint, e.g. ["Xposition", ..., "Zrotation", ...]
    end_site: np.ndarray  # bool [J]

    def index(self, name: str) -> int:
        return self.names.index(name)


@dataclass
class Bvh:
    skeleton: Skeleton
    motion: np.ndarray  # float64 [T, C], channel values in file order
    frame_time: float
    channel_start: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))  # [J]

    @property
    def fps(self) -> float:
        return 1.0 / self.frame_time

    @property
    def n_frames(self) -> int:
        return self.motion.shape[0]


def _tokens(text: str):
    for tok in re.split(r"\s+", text):
        if tok:
            yield tok


def _short(token: str, limit: int = 24) -> str:
    """A token quoted for a message, cut short: a file's stray token may be any length."""
    return repr(token if len(token) <= limit else token[:limit] + "...")


def _count(token: str, what: str) -> int:
    if not token.isdigit():
        raise BvhError(f"{what} needs a count, got {_short(token)}")
    return int(token)


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _number(token: str, what: str) -> float:
    try:
        value = float(token)
    except ValueError:
        raise BvhError(f"{what}: {_short(token)} is not a number") from None
    if not np.isfinite(value):
        raise BvhError(f"{what}: {_short(token)} is not a finite number")
    if abs(value) > MAX_MAGNITUDE:
        raise BvhError(f"{what}: {_short(token)} is beyond ±{MAX_MAGNITUDE:g}")
    return value


def parse_bvh(text: str) -> Bvh:
    """Parse a BVH file's text. Raises BvhError on a malformed file."""
    head, sep, motion_text = text.partition("MOTION")
    if not sep:
        raise BvhError("no MOTION section")
    toks = list(_tokens(head))
    if not toks or toks[0] != "HIERARCHY":
        raise BvhError("file does not start with HIERARCHY")
    names: list[str] = []
    parents: list[int] = []
    offsets: list[list[float]] = []
    channels: list[list[str]] = []
    end_site: list[bool] = []
    stack: list[int] = []
    pending: int | None = None  # joint declared, waiting for its "{"
    i = 1
    try:
        while i < len(toks):
            t = toks[i]
            if t in ("ROOT", "JOINT") or (t == "End" and toks[i + 1] == "Site"):
                is_end = t == "End"
                if is_end:
                    if not stack:
                        raise BvhError("End Site outside a joint")
                    name = names[stack[-1]] + "_End"
                    i += 2
                else:
                    name = toks[i + 1]
                    i += 2
                    if t == "JOINT" and not stack:
                        raise BvhError(f"JOINT {_short(name)} outside a ROOT")
                names.append(name)
                parents.append(stack[-1] if stack else -1)
                offsets.append([0.0, 0.0, 0.0])
                channels.append([])
                end_site.append(is_end)
                pending = len(names) - 1
            elif t == "{":
                if pending is None:
                    raise BvhError("unexpected '{'")
                stack.append(pending)
                pending = None
                i += 1
            elif t == "}":
                if not stack:
                    raise BvhError("unbalanced '}'")
                stack.pop()
                i += 1
            elif t == "OFFSET":
                if not stack:
                    raise BvhError("OFFSET outside a joint")
                offsets[stack[-1]] = [_number(v, f"OFFSET of {_short(names[stack[-1]])}") for v in toks[i + 1 : i + 4]]
                i += 4
            elif t == "CHANNELS":
                n = _count(toks[i + 1], "CHANNELS")
                chans = toks[i + 2 : i + 2 + n]
                for c in chans:
                    if len(c) != 9 or c[0] not in _AXES or c[1:] not in ("position", "rotation"):
                        raise BvhError(f"unknown channel {_short(c)} on {_short(names[stack[-1]])}")
                channels[stack[-1]] = chans
                i += 2 + n
            else:
                raise BvhError(f"unexpected token {_short(t)} in HIERARCHY")
    except IndexError as exc:
        raise BvhError("HIERARCHY ends early") from exc
    if stack:
        raise BvhError("unclosed '{' in HIERARCHY")
    if not names:
        raise BvhError("no joints")

    m = re.search(r"Frames:\s*(\d+)\s*Frame Time:\s*([-+0-9.eE]+)", motion_text)
    if not m:
        raise BvhError("MOTION lacks 'Frames:' / 'Frame Time:'")
    n_frames, frame_time = int(m.group(1)), _number(m.group(2), "Frame Time")
    if not MIN_FRAME_TIME <= frame_time <= MAX_FRAME_TIME:
        raise BvhError(f"bad Frame Time {frame_time:g}: seconds per frame must be {MIN_FRAME_TIME:g} to {MAX_FRAME_TIME:g}")
    n_chan = sum(len(c) for c in channels)
    tokens = motion_text[m.end() :].split()
    try:
        values = np.array(tokens, dtype=np.float64)
    except ValueError:
        bad = next(k for k, tok in enumerate(tokens) if not _is_float(tok))
        raise BvhError(f"MOTION value {bad} (frame {bad // max(n_chan, 1)}) is {_short(tokens[bad])}, not a number") from None
    if not np.isfinite(values).all():
        bad = int(np.flatnonzero(~np.isfinite(values))[0])
        raise BvhError(f"MOTION value {bad} (frame {bad // max(n_chan, 1)}) is {_short(tokens[bad])}, not a finite number")
    if (np.abs(values) > MAX_MAGNITUDE).any():
        bad = int(np.flatnonzero(np.abs(values) > MAX_MAGNITUDE)[0])
        raise BvhError(f"MOTION value {bad} (frame {bad // max(n_chan, 1)}) is {_short(tokens[bad])}, beyond ±{MAX_MAGNITUDE:g}")
    if values.size < n_frames * n_chan:
        raise BvhError(f"MOTION has {values.size} values, expected {n_frames} x {n_chan}")
    motion = values[: n_frames * n_chan].reshape(n_frames, n_chan)
    starts = np.cumsum([0] + [len(c) for c in channels])[:-1]
    skel = Skeleton(
        names=names,
        parents=np.asarray(parents, dtype=np.int64),
        offsets=np.asarray(offsets, dtype=np.float64),
        channels=channels,
        end_site=np.asarray(end_site, dtype=bool),
    )
    return Bvh(skel, motion, frame_time, np.asarray(starts, dtype=np.int64))


def read_bvh(path: str | Path) -> Bvh:
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise BvhError(f"not a BVH text file: byte {err.start} is not UTF-8 or ASCII text") from None
    return parse_bvh(text)


def axis_rotation(axis: int, degrees: np.ndarray) -> np.ndarray:
    """Rotation matrices [T, 3, 3] about one axis (right-handed, counter-clockwise for positive angles)."""
    a = np.deg2rad(np.asarray(degrees, dtype=np.float64))
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    out[..., axis, axis] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = -s
    out[..., j, i] = s
    return out


def local_transforms(bvh: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """Per joint local rotation [T, J, 3, 3] and translation [T, J, 3]."""
    sk, T = bvh.skeleton, bvh.n_frames
    J = len(sk.names)
    rot = np.broadcast_to(np.eye(3), (T, J, 3, 3)).copy()
    trans = np.broadcast_to(sk.offsets, (T, J, 3)).copy()
    for j, chans in enumerate(sk.channels):
        start = bvh.channel_start[j]
        for k, c in enumerate(chans):
            axis = _AXES[c[0]]
            col = bvh.motion[:, start + k]
            if c[1:] == "position":
                trans[:, j, axis] = col
            else:
                rot[:, j] = rot[:, j] @ axis_rotation(axis, col)
    return rot, trans


def forward_kinematics(bvh: Bvh) -> tuple[np.ndarray, np.ndarray]:
    """World joint positions [T, J, 3] and world rotations [T, J, 3, 3] (End Sites included)."""
    rot, trans = local_transforms(bvh)
    parents = bvh.skeleton.parents
    world_rot = np.empty_like(rot)
    world_pos = np.empty_like(trans)
    for j, p in enumerate(parents):  # parents always precede children in a BVH
        if p < 0:
            world_rot[:, j] = rot[:, j]
            world_pos[:, j] = trans[:, j]
        else:
            world_rot[:, j] = world_rot[:, p] @ rot[:, j]
            world_pos[:, j] = world_pos[:, p] + np.einsum("tij,tj->ti", world_rot[:, p], trans[:, j])
    return world_pos, world_rot


def bvh_to_coco3d(bvh: Bvh, rig_maps=None):
    """FK, then the first rig map (built-ins unless ``rig_maps`` is given) that covers the skeleton.

    Raises rigmap.RigMapError naming, for each map, the joints it could not find."""
    from .convert import from_world
    from .rigmap import choose_rig_map

    rig, found = choose_rig_map(bvh.skeleton.names, rig_maps)
    pos, rot = forward_kinematics(bvh)
    return from_world(pos, rot, found, rig, bvh.fps)
