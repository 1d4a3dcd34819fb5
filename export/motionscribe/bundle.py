"""A shipped model bundle (public/models/<id>/) from trained checkpoints, as a bundle config says.

    cd export && uv run python -m motionscribe.bundle --config configs/bundle_bandai.json --out ../public/models/bandai

The config (export/configs/bundle_*.json, paths relative to export/) names the tokenizer checkpoints (required),
the generator checkpoints (left out while they do not exist), metrics files to copy (when present), the
provenance, how the graphs store the weights ("weights": "fp32", the default, or "int8": motionscribe.int8_weights),
and the text encoder: a folder holding `text_encoder.json` (the browser MiniLM bundle,
public/models/minilm/), which the manifest points at through a relative path instead of copying its ONNX.
Writes the ONNX graphs (each checked against torch with onnxruntime), manifest.json (validated), a NOTICE with
the licence terms, and the bundle's entry in public/models/index.json.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from . import bundle_parts, checkpoints
from .int8_weights import check_weights, round_as_stored
from .manifest import MANIFEST_NAME, BundleError, build_manifest, onnx_roles, sha256_file, validate_bundle, write_manifest
from .models.vq import MotionVQ
from .paths import EXPORT_DIR, MODELS_DIR
from .version import code_version
INDEX_NAME = "index.json"
NOTICE_NAME = "NOTICE"
TEXT_ENCODER_JSON = "text_encoder.json"


@dataclass
class Checkpoint:
    path: Path
    state: dict

    @property
    def step(self) -> int | None:
        return self.state.get("step")

    def build(self, kind: str | tuple[str, ...], weights: str = "fp32") -> torch.nn.Module:
        """The model it records, which must be of `kind` (checkpoints.build), its weights rounded to int8
        where `weights` says so (the exported graphs then store them as int8)."""
        try:
            model = checkpoints.build(self.state, kind, self.path)
        except checkpoints.CheckpointError as err:
            raise BundleError(str(err)) from None
        round_as_stored(weights, model)
        return model


def resolve(path: str | Path, base: Path = EXPORT_DIR) -> Path:
    return Path(os.path.normpath(base / path))  # absolute paths stay as given; no symlinks followed


def weights_of(config: dict) -> str:
    """The config's "weights", checked (int8_weights.WEIGHTS)."""
    try:
        return check_weights(config.get("weights", "fp32"))
    except ValueError as err:
        raise BundleError(f"bundle config: {err}") from None


def load_checkpoint(path: Path) -> Checkpoint:
    try:
        return Checkpoint(path, checkpoints.read(path))
    except checkpoints.CheckpointError as err:
        raise BundleError(str(err)) from None


def _describe(name: str, ckpt: Checkpoint) -> str:
    where = ckpt.path.relative_to(EXPORT_DIR).as_posix() if ckpt.path.is_relative_to(EXPORT_DIR) else str(ckpt.path)
    unfinished = " (latest.pt: training not finished)" if ckpt.path.name == "latest.pt" else ""
    return f"{name}: {where}, step {ckpt.step}{unfinished}"


def load_tokenizers(config: dict, allow_latest: bool) -> tuple[dict[str, MotionVQ], list[str], dict[str, str]]:
    """(models, provenance notes, sha256 of each checkpoint file) by tokenizer id."""
    models, notes, digests = {}, [], {}
    for item in config["tokenizers"]:
        path = checkpoints.find(resolve(item["checkpoint"]), allow_latest=allow_latest)
        if path is None:
            raise BundleError(f"tokenizer {item['id']}: no checkpoint at {item['checkpoint']}"
                              + ("" if allow_latest else " (--allow-latest takes latest.pt)"))
        ckpt = load_checkpoint(path)
        models[item["id"]] = ckpt.build(checkpoints.TOKENIZER, weights_of(config))
        digests[item["id"]] = sha256_file(path)
        notes.append(_describe(f"tokenizer {item['id']}", ckpt))
    return models, notes, digests


def _check_generator(item: dict, ckpt: Checkpoint, model, tokenizer: MotionVQ, tokenizer_sha: str,
                     text_hidden: int) -> None:
    checkpoints.check_pair(tokenizer, ckpt.state, kind=item["kind"], tokenizer_sha256=tokenizer_sha,
                           generator_name=f"generator {item['id']}", tokenizer_name=f"tokenizer {item['tokenizer']}",
                           sha_hint="; retrain it over these tokens or name its tokenizer", error=BundleError)
    cfg = model.config
    if cfg.text_dim != text_hidden:
        raise BundleError(f"generator {item['id']}: text_dim {cfg.text_dim} != the text encoder's {text_hidden}")


def export_generators(config: dict, out_dir: Path, tokenizers: dict[str, MotionVQ], text_hidden: int,
                      allow_latest: bool, tokenizer_shas: dict[str, str]) -> tuple[list[dict], list[str]]:
    """Generators whose checkpoints exist, exported; a note for each one exported or left out."""
    entries, notes = [], []
    for item in config.get("generators", []):
        if item["tokenizer"] not in tokenizers:
            raise BundleError(f"generator {item['id']}: unknown tokenizer {item['tokenizer']!r}")
        path = checkpoints.find(resolve(item["checkpoint"]), allow_latest=allow_latest)
        length_path = None
        if item.get("length_estimator"):
            length_path = checkpoints.find(resolve(item["length_estimator"]), allow_latest=allow_latest)
        if path is None or (item.get("length_estimator") and length_path is None):
            notes.append(f"generator {item['id']}: left out (no checkpoint yet)")
            continue
        ckpt = load_checkpoint(path)
        tokenizer = tokenizers[item["tokenizer"]]
        tokenizer_sha = tokenizer_shas[item["tokenizer"]]
        if item["kind"] not in ("autoregressive", "masked"):
            raise BundleError(f"generator {item['id']}: unknown kind {item['kind']!r}")
        model = ckpt.build(item["kind"], weights_of(config))
        _check_generator(item, ckpt, model, tokenizer, tokenizer_sha, text_hidden)
        length = None
        if length_path is not None:
            length_ckpt = load_checkpoint(length_path)
            length = length_ckpt.build(checkpoints.LENGTH, weights_of(config))
            if length.config.max_tokens != model.config.max_tokens or length.config.text_dim != text_hidden:
                raise BundleError(f"generator {item['id']}: length estimator max_tokens/text_dim do not match")
            notes.append(_describe(f"generator {item['id']} length estimator", length_ckpt))
        export = (bundle_parts.export_autoregressive if item["kind"] == "autoregressive"
                  else bundle_parts.export_masked)
        entries.append(export(out_dir, item["id"], item["title"], item["tokenizer"], model, length,
                              item.get("defaults", {})))
        notes.append(_describe(f"generator {item['id']}", ckpt))
    return entries, notes


def shared_text_encoder(text_dir: Path, out_dir: Path) -> dict:
    """The manifest's text_encoder block for a text encoder kept in its own folder (not copied): its
    `text_encoder.json` "manifest_entry" with the paths made relative to the new bundle folder."""
    info = json.loads((text_dir / TEXT_ENCODER_JSON).read_text(encoding="utf-8"))
    entry = json.loads(json.dumps(info["manifest_entry"]))
    # abspath, not resolve: a symlinked sibling folder stays a sibling
    relative = Path(os.path.relpath(os.path.abspath(text_dir), os.path.abspath(out_dir))).as_posix()
    onnx_path = text_dir / entry["onnx"]["file"]
    if sha256_file(onnx_path) != entry["onnx"]["sha256"]:
        raise BundleError(f"{onnx_path}: sha256 differs from {TEXT_ENCODER_JSON}; re-export the text encoder")
    entry["onnx"]["file"] = f"{relative}/{entry['onnx']['file']}"
    entry["tokenizer_dir"] = os.path.normpath(f"{relative}/{entry['tokenizer_dir']}").replace(os.sep, "/")
    return entry


def shared_normalisation(tokenizers: dict[str, MotionVQ]) -> tuple[np.ndarray | None, np.ndarray | None]:
    """The per-joint mean/std when every tokenizer uses the same (they are inside each graph anyway)."""
    means = [vq.mean.numpy() for vq in tokenizers.values()]
    stds = [vq.std.numpy() for vq in tokenizers.values()]
    if all(np.allclose(m, means[0], atol=1e-6) for m in means) and all(np.allclose(s, stds[0], atol=1e-6) for s in stds):
        return means[0], stds[0]
    return None, None


def collect_metrics(spec: dict | None) -> dict | None:
    """Numeric leaves named in spec["keys"] of each metrics file that exists, keyed by their dotted path."""
    if not spec:
        return None
    values, sources = {}, []
    keys = set(spec["keys"])
    for name in spec["files"]:
        path = resolve(name)
        if not path.is_file():
            continue
        document = json.loads(path.read_text(encoding="utf-8"))
        stem = path.stem
        for key, value in _numeric_leaves(document):
            if key.rsplit(".", 1)[-1] in keys:
                values[f"{stem}.{key}"] = value
        stamp = ", ".join(f"{k} {document[k]}" for k in ("created", "code_version") if k in document)
        sources.append(f"export/{name}" + (f" ({stamp})" if stamp else ""))
    if not sources:
        return None
    return {"source": "; ".join(sources), "values": values}


def _numeric_leaves(obj, prefix: str = ""):
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _numeric_leaves(value, f"{prefix}{key}.")
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool) and np.isfinite(obj):
        yield prefix[:-1], float(obj)


def notice_text(config: dict, text_encoder: dict, text_licence: str | None) -> str:
    p = config["provenance"]
    use = ("Commercial use is allowed." if p["commercial_use"] else
           "NON-COMMERCIAL USE ONLY. The model weights in this folder were trained on data licensed "
           f"{p['licence']}; they may be used under the same terms only: no commercial use, attribution required.")
    lines = [f"{config['title']} ({config['id']})", "", use, "", f"Training data: {p['data']}"]
    if p.get("source_url"):
        lines.append(f"Source: {p['source_url']}")
    lines.append(f"Licence: {p['licence']}" + (f" ({p['licence_url']})" if p.get("licence_url") else ""))
    if p.get("citation"):
        lines += ["", "Please cite:", p["citation"]]
    folder = text_encoder["tokenizer_dir"]
    lines += ["", f"The text encoder ({text_encoder['name']}) is not in this folder but in {folder}/, under its own "
              f"licence: {text_licence or 'see that folder'}.", ""]
    return "\n".join(lines)


def provenance(config: dict, notes: list[str]) -> dict:
    p = config["provenance"]
    out = {"data": p["data"], "licence": p["licence"], "commercial_use": p["commercial_use"]}
    if p.get("citation"):
        out["citation"] = p["citation"]
    out["created"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    out["code_version"] = code_version()
    text = [p["notes"]] if p.get("notes") else []
    if p.get("source_url"):
        text.append(f"Data source: {p['source_url']}.")
    if weights_of(config) == "int8":
        text.append("Large weights are stored as int8 (weight-only, one scale per output channel; "
                    "export/motionscribe/int8_weights.py), the values the generation results measure.")
    text.append(f"Written by export/motionscribe/bundle.py; see {NOTICE_NAME}. " + "; ".join(notes) + ".")
    out["notes"] = " ".join(text)
    return out


def build_bundle(config: dict, out_dir: str | Path, allow_latest: bool = False) -> dict:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    text_dir = resolve(config["text_encoder"])
    text_encoder = shared_text_encoder(text_dir, out_dir)
    tokenizers, notes, tokenizer_shas = load_tokenizers(config, allow_latest)
    tokenizer_entries = bundle_parts.export_tokenizers(out_dir, tokenizers)
    generators, generator_notes = export_generators(config, out_dir, tokenizers, text_encoder["hidden_size"],
                                                    allow_latest, tokenizer_shas)
    motion = config["motion"]
    mean, std = shared_normalisation(tokenizers)
    manifest = build_manifest(
        id=config["id"], title=config["title"], description=config.get("description"),
        motion=bundle_parts.motion_block(motion["fps"], motion["max_frames"], motion["min_frames"], motion["origin"],
                                         motion["unit"], motion.get("y_axis", "down"), mean, std),
        text_encoder=text_encoder, tokenizers=tokenizer_entries, generators=generators,
        metrics=collect_metrics(config.get("metrics")), provenance=provenance(config, notes + generator_notes))
    manifest = bundle_parts.round_floats(manifest)
    manifest.update(_kept_understanding(out_dir))
    write_manifest(out_dir, manifest)
    text_licence = json.loads((text_dir / TEXT_ENCODER_JSON).read_text(encoding="utf-8")).get("licence")
    (out_dir / NOTICE_NAME).write_text(notice_text(config, text_encoder, text_licence), encoding="utf-8")
    _remove_stale_onnx(out_dir, manifest)
    return validate_bundle(out_dir)


def _kept_understanding(out_dir: Path) -> dict:
    """The previous manifest's `understanding` entry while its file is still the one it names: that file
    (motionscribe.eval.understanding) depends on the text encoder and the data, not on the graphs rebuilt here."""
    previous = out_dir / MANIFEST_NAME
    if not previous.is_file():
        return {}
    entry = json.loads(previous.read_text(encoding="utf-8")).get("understanding")
    if not entry or not (out_dir / entry["file"]).is_file() or sha256_file(out_dir / entry["file"]) != entry["sha256"]:
        return {}
    return {"understanding": entry}


def _remove_stale_onnx(out_dir: Path, manifest: dict) -> None:
    """ONNX files a previous build wrote that this manifest no longer names (a renamed tokenizer, say)."""
    named = {entry["file"] for _, _, entry in onnx_roles(manifest)}
    for path in out_dir.glob("*.onnx"):
        if path.name not in named:
            path.unlink()


def update_index(index_path: str | Path, bundle_id: str, manifest_path: str, title: str, make_default: bool) -> dict:
    """Adds or replaces the bundle's entry in models/index.json (keeping its place); the default changes only
    when asked (or when the index is new)."""
    index_path = Path(index_path)
    if index_path.is_file():
        index = json.loads(index_path.read_text(encoding="utf-8"))
    else:
        index = {"default": bundle_id, "bundles": []}
    entry = {"id": bundle_id, "path": manifest_path, "title": title}
    bundles = index["bundles"]
    where = next((i for i, b in enumerate(bundles) if b["id"] == bundle_id), None)
    if where is None:
        bundles.append(entry)
    else:
        bundles[where] = entry
    if make_default:
        index["default"] = bundle_id
    index_path.write_text(json.dumps(index, indent=2) + "\n", encoding="utf-8")
    return index


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--config", type=Path, required=True)
    parser.add_argument("--out", type=Path, help="bundle folder (default: public/models/<id>)")
    parser.add_argument("--index", type=Path, help="models index to update (default: index.json beside --out)")
    parser.add_argument("--no-index", action="store_true", help="leave the models index alone")
    parser.add_argument("--allow-latest", action="store_true",
                        help="take latest.pt where final.pt is missing (a preview of unfinished training)")
    args = parser.parse_args(argv)
    config = json.loads(args.config.read_text(encoding="utf-8"))
    out = args.out or MODELS_DIR / config["id"]
    manifest = build_bundle(config, out, args.allow_latest)
    for path in sorted(out.iterdir()):
        if path.is_file():
            print(f"{path.stat().st_size:>9}  {path.name}")
    print(f"{manifest['id']}: {len(manifest['tokenizers'])} tokenizers, {len(manifest['generators'])} generators")
    if not args.no_index:
        index_path = args.index or out.parent / INDEX_NAME
        manifest_path = Path(os.path.relpath(out.resolve() / "manifest.json", index_path.parent.resolve())).as_posix()
        index = update_index(index_path, config["id"], manifest_path, config["title"], bool(config.get("default")))
        print(f"{index_path}: {len(index['bundles'])} bundles, default {index['default']!r}")


if __name__ == "__main__":
    main()
