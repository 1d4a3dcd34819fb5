"""What made a motion of the Python API, in the motion file's `provenance` layout (contracts/motion.schema.json;
web/app/provenance.ts writes the same for the app): prompt, generator, seed, duration, token count, sampling,
bundle; for a chained or composed generation every segment (with its part) and seam; for a prefix generation
the step it was written from."""
from __future__ import annotations

import datetime

from .version import code_version

APP = "MotionScribe Python API"


def _sampling(settings, kind: str) -> dict:
    out = {"temperature": float(settings.temperature), "top_k": int(settings.top_k), "top_p": float(settings.top_p),
           "guidance_scale": float(settings.guidance_scale)}
    if kind == "masked":
        out["steps"] = int(settings.steps)
    return out


def _duration(seconds) -> str | float:
    return "auto" if seconds == "auto" else float(seconds)


def generation_provenance(manifest: dict, gen: dict, *, prompt: str, seed: int, duration, token_count: int,
                          settings, prefix=(), style: str | None = None, conditioning: str | None = None) -> dict:
    """A plain generation's provenance (source "generated", created now, this API as the app). An
    autoregressive generation from a prefix of k codes records one edit, "resample_from" step k: the first k
    codes were kept (from the motion it continues) and the rest written by this prompt and seed."""
    made = manifest.get("provenance", {})
    bundle = {"id": manifest["id"], "title": manifest["title"],
              **{k: made[k] for k in ("code_version", "created") if k in made}}
    out = {"source": "generated",
           "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
           "app": f"{APP} ({code_version()})", "prompt": prompt,
           "generator": {"id": gen["id"], "title": gen["title"], "kind": gen["kind"]}, "seed": int(seed),
           "duration": _duration(duration), "token_count": int(token_count),
           "sampling": _sampling(settings, gen["kind"]), "bundle": bundle}
    if style is not None:
        out["style"] = {"id": style, **({"conditioning": conditioning} if conditioning is not None else {})}
    if len(prefix):
        out["edits"] = [{"kind": "resample_from", "start_step": len(prefix), "token_count": int(token_count),
                         "prompt": prompt, "seed": int(seed)}]
    return out


def chain_prompt(segments) -> str:
    """Segments as one prompt, as the app writes it: "<base> while <part>", joined by ", then "."""
    return ", then ".join(s.text for s in segments)


def chain_provenance(manifest: dict, gen: dict, motion, downsample: int, style: str | None = None) -> dict:
    """A chained or composed generation (an editing_bundle.ChainedMotion): the plain fields (duration: the segments'
    seconds summed when every one is fixed, else "auto") plus each segment and seam in frames."""
    segments = [r.segment for r in motion.segments]
    fixed = all(s.seconds != "auto" for s in segments)
    duration = sum(float(s.seconds) for s in segments) if fixed else "auto"
    out = generation_provenance(manifest, gen, prompt=chain_prompt(segments), seed=motion.seed, duration=duration,
                                token_count=len(motion.tokens), settings=motion.settings, style=style)
    rows = []
    for r in motion.segments:
        row = {"prompt": r.segment.base, "duration": _duration(r.segment.seconds), "seed": r.seed,
               "start_frame": r.span[0] * downsample, "end_frame": r.span[1] * downsample}
        if r.segment.part is not None:
            row["part"] = {"prompt": r.segment.part, "parts": list(r.segment.parts), "seed": r.part_seed}
        rows.append(row)
    out["chain"] = {"segments": rows,
                    "seams": [{"start_frame": s.editable[0] * downsample, "end_frame": s.editable[1] * downsample,
                               "seed": s.seed} for s in motion.seams]}
    return out
