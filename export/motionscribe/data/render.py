"""Look at motion: PNG sheets (a strip of frames per clip) and animated GIFs, OpenPose colours.

    uv run python -m motionscribe.data.render --data ../data/bandai --one-per-content --out ../docs/img/dataset-sheet.png
    uv run python -m motionscribe.data.render --data ../data/bandai --ids dataset-2_run_normal_001 --gif run.gif
"""
from __future__ import annotations

import argparse
import textwrap
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ..skeleton import COLORS, LIMBS

BG = (16, 16, 20)
TEXT = (230, 230, 230)
MUTED = (120, 120, 130)


def _font(size: int):
    for name in ("DejaVuSans.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    return ImageFont.load_default()


def draw_pose(draw: ImageDraw.ImageDraw, pose: np.ndarray, to_px, visible: np.ndarray | None = None,
              width: int = 3, radius: int = 3) -> None:
    """Draw one [18, 2] pose; ``to_px`` maps motion units [N, 2] to pixels."""
    px = to_px(pose)
    vis = np.ones(18, bool) if visible is None else visible.astype(bool)
    for i, (a, b) in enumerate(LIMBS):
        if vis[a] and vis[b]:
            draw.line([tuple(px[a]), tuple(px[b])], fill=COLORS[i], width=width)
    for j in range(18):
        if vis[j]:
            x, y = px[j]
            draw.ellipse([x - radius, y - radius, x + radius, y + radius], fill=COLORS[j])


def strip(motion: np.ndarray, visible: np.ndarray | None, n_frames: int = 8, cell: tuple[int, int] = (110, 150),
          scale: float | None = None) -> Image.Image:
    """A row of ``n_frames`` evenly spaced frames. Each cell follows the mid-hip horizontally (so a walk stays
    in view); the shift is written under the cell in motion units. Vertical position is kept."""
    w, h = cell
    T = motion.shape[0]
    idx = np.linspace(0, T - 1, min(n_frames, T)).round().astype(int)
    scale = scale or h / 1.35
    img = Image.new("RGB", (w * len(idx), h + 14), BG)
    d = ImageDraw.Draw(img)
    small = _font(10)
    mid_hip0 = 0.5 * (motion[0, 8] + motion[0, 11])
    for k, t in enumerate(idx):
        dx = 0.5 * (motion[t, 8, 0] + motion[t, 11, 0])
        ox, oy = k * w + w / 2, h * 0.45 - mid_hip0[1] * scale

        def to_px(p, ox=ox, oy=oy, dx=dx):
            return np.stack([ox + (p[:, 0] - dx) * scale, oy + p[:, 1] * scale], -1).round().astype(int).tolist()

        d.line([(k * w, 0), (k * w, h)], fill=(40, 40, 48))
        draw_pose(d, motion[t], to_px, None if visible is None else visible[t])
        d.text((k * w + 3, h), f"t{t} x{dx:+.2f}", fill=MUTED, font=small)
    return img


def sheet(clips: list[dict], n_frames: int = 8, cell=(110, 150), text_w: int = 230, columns: int = 1) -> Image.Image:
    """clips: dicts with motion, visible (optional), caption, title; rows laid out in ``columns``."""
    rows = []
    font, small = _font(13), _font(11)
    for c in clips:
        s = strip(c["motion"], c.get("visible"), n_frames, cell)
        row = Image.new("RGB", (text_w + s.width, s.height), BG)
        row.paste(s, (text_w, 0))
        d = ImageDraw.Draw(row)
        d.text((6, 6), c.get("title", ""), fill=TEXT, font=font)
        d.multiline_text((6, 26), "\n".join(textwrap.wrap(c.get("caption", ""), 32)), fill=MUTED, font=small)
        rows.append(row)
    W, H = max(r.width for r in rows) + 2, max(r.height for r in rows) + 2
    per_col = -(-len(rows) // columns)
    out = Image.new("RGB", (W * min(columns, len(rows)), H * per_col), (50, 50, 60))
    for k, r in enumerate(rows):
        out.paste(r, ((k // per_col) * W, (k % per_col) * H))
    return out


def gif(motion: np.ndarray, visible: np.ndarray | None, path: str | Path, fps: float = 20.0,
        size: tuple[int, int] = (320, 320), caption: str = "") -> None:
    """Animated GIF with a fixed view that contains the whole clip (travel visible)."""
    lo = motion.reshape(-1, 2).min(0) - 0.15
    hi = motion.reshape(-1, 2).max(0) + 0.15
    W, H = size
    scale = min(W / (hi[0] - lo[0]), (H - 20) / (hi[1] - lo[1]))
    off = np.array([W / 2, (H - 20) / 2 + 20]) - scale * (lo + hi) / 2
    font = _font(11)
    frames = []
    for t in range(motion.shape[0]):
        im = Image.new("RGB", size, BG)
        d = ImageDraw.Draw(im)
        draw_pose(d, motion[t], lambda p: (p * scale + off).round().astype(int).tolist(),
                  None if visible is None else visible[t])
        d.text((4, 4), caption[:60], fill=TEXT, font=font)
        frames.append(im.convert("P", palette=Image.Palette.ADAPTIVE))
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)


def main(argv=None) -> None:
    from .dataset import MotionDataset

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", required=True, help="a built dataset folder")
    ap.add_argument("--ids", nargs="*", default=[], help="clip ids to render")
    ap.add_argument("--one-per-content", action="store_true", help="one clip per content, with its caption")
    ap.add_argument("--split", default=None, help="only clips of this split")
    ap.add_argument("--mirror", action="store_true", help="with --one-per-content: pick mirrored clips")
    ap.add_argument("--frames", type=int, default=8)
    ap.add_argument("--columns", type=int, default=1)
    ap.add_argument("--out", help="PNG sheet path")
    ap.add_argument("--gif", help="GIF path (first selected clip)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--style", default="normal", help="with --one-per-content: preferred style ('' for any)")
    args = ap.parse_args(argv)

    ds = MotionDataset(args.data, split=args.split)
    items = [ds.index_of(i) for i in args.ids]
    if args.one_per_content:
        items += ds.one_per_content(mirror=args.mirror, seed=args.seed, prefer_style=args.style or None)
    if not items:
        ap.error("nothing selected: pass --ids or --one-per-content")
    clips = []
    for i in items:
        meta = ds.meta(i)
        clips.append({
            "motion": ds.motion(i), "visible": ds.visible(i), "caption": meta["captions"][0],
            "title": f"{meta['content']} / {meta['style']}" + (" (mirror)" if meta["mirror"] else ""),
        })
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        sheet(clips, args.frames, columns=args.columns).save(args.out, optimize=True)
        print(f"wrote {args.out} ({len(clips)} clips)")
    if args.gif:
        gif(clips[0]["motion"], clips[0]["visible"], args.gif, ds.fps, caption=clips[0]["caption"])
        print(f"wrote {args.gif}")


if __name__ == "__main__":
    main()
