"""Model bundle manifests: build, write and validate `manifest.json` against `contracts/manifest.schema.json`.

A bundle is one folder holding `manifest.json` and the files it names. `validate_bundle` checks the schema and
that every file the manifest names exists with the recorded size and sha256 (the text tokenizer's files too, when
`text_encoder.tokenizer_files` records them), and that each ONNX graph has the I/O the manifest records and the
contract (contracts/README.md) requires for its role. `write_manifest` records the tokenizer files' sums.
"""
from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import onnx

from .checksum import sha256_file
from .paths import CONTRACTS_DIR

SCHEMA_PATH = CONTRACTS_DIR / "manifest.schema.json"
MANIFEST_NAME = "manifest.json"
SCHEMA_VERSION = 1
# The text tokenizer's files in text_encoder.tokenizer_dir (web/contracts/manifest.ts TOKENIZER_FILE_NAMES).
TOKENIZER_FILE_NAMES = ("tokenizer.json", "tokenizer_config.json")

# Exact I/O names per role, from contracts/README.md.
CONTRACT_IO = {
    "text_encoder": (["input_ids", "attention_mask"], ["token_states", "sentence_embedding"]),
    "tokenizer_encoder": (["motion"], ["tokens"]),
    "tokenizer_decoder": (["tokens"], ["motion"]),
    "autoregressive": (["token", "step", "cross_k", "cross_v", "memory_bias", "cache_k", "cache_v"],
                       ["logits", "new_k", "new_v"]),
    "autoregressive_text": (["text_states", "text_mask"], ["cross_k", "cross_v", "memory_bias"]),
    "masked": (["tokens", "text_states", "text_mask"], ["logits"]),
    "length_estimator": (["sentence_embedding"], ["length_logits"]),
}

_ONNX_DTYPES = {
    onnx.TensorProto.FLOAT: "float32",
    onnx.TensorProto.INT64: "int64",
    onnx.TensorProto.INT32: "int32",
    onnx.TensorProto.BOOL: "bool",
}


class BundleError(ValueError):
    pass


def load_schema() -> dict:
    return json.loads(SCHEMA_PATH.read_text(encoding="utf-8"))


def _tensor_info(value_info) -> dict:
    tensor_type = value_info.type.tensor_type
    if tensor_type.elem_type not in _ONNX_DTYPES:
        raise BundleError(f"{value_info.name}: unsupported dtype {tensor_type.elem_type}")
    shape = []
    for dim in tensor_type.shape.dim:
        if dim.HasField("dim_value"):
            shape.append(int(dim.dim_value))
        elif dim.HasField("dim_param"):
            shape.append(dim.dim_param)
        else:
            raise BundleError(f"{value_info.name}: a dimension has neither a size nor a name")
    return {"name": value_info.name, "dtype": _ONNX_DTYPES[tensor_type.elem_type], "shape": shape}


def graph_io(model: onnx.ModelProto) -> tuple[list[dict], list[dict]]:
    initializers = {init.name for init in model.graph.initializer}
    inputs = [_tensor_info(v) for v in model.graph.input if v.name not in initializers]
    outputs = [_tensor_info(v) for v in model.graph.output]
    return inputs, outputs


def onnx_opset(model: onnx.ModelProto) -> int:
    return next(int(o.version) for o in model.opset_import if o.domain in ("", "ai.onnx"))


def onnx_entry(path: str | Path, bundle_dir: str | Path | None = None) -> dict:
    """Manifest `onnx_file` entry for an ONNX file, with I/O read from the graph itself."""
    path = Path(path)
    model = onnx.load(str(path), load_external_data=False)
    inputs, outputs = graph_io(model)
    file = path.name if bundle_dir is None else path.resolve().relative_to(Path(bundle_dir).resolve()).as_posix()
    return {
        "file": file,
        "sha256": sha256_file(path),
        "bytes": path.stat().st_size,
        "opset": onnx_opset(model),
        "inputs": inputs,
        "outputs": outputs,
    }


def validate_manifest(manifest: dict) -> None:
    """Schema check plus the cross-references the schema cannot express."""
    version = manifest.get("schema_version") if isinstance(manifest, dict) else None
    if version is not None and version != SCHEMA_VERSION:
        # Said first and alone: a newer format's other differences would only bury it.
        raise BundleError(f"manifest has schema_version {json.dumps(version)}, and this code reads schema_version "
                          f"{SCHEMA_VERSION} manifests only: the bundle was written for another version of MotionScribe")
    try:
        jsonschema.Draft7Validator(load_schema()).validate(manifest)
    except jsonschema.ValidationError as err:
        raise BundleError(f"manifest does not match the schema at {list(err.absolute_path)}: {err.message}") from err
    sums = manifest["text_encoder"].get("tokenizer_files")
    for name in TOKENIZER_FILE_NAMES if sums is not None else ():
        if not any(f["file"] == name for f in sums):
            raise BundleError(f"text_encoder.tokenizer_files has no entry for {name}")
    tokenizers = {t["id"]: t for t in manifest["tokenizers"]}
    if len(tokenizers) != len(manifest["tokenizers"]):
        raise BundleError("tokenizer ids must be unique")
    if len({g["id"] for g in manifest["generators"]}) != len(manifest["generators"]):
        raise BundleError("generator ids must be unique")
    for tok in manifest["tokenizers"]:
        groups = tok.get("joint_groups")
        if tok["kind"] == "joint2d":
            if groups is None or len(groups) != tok["columns"]:
                raise BundleError(f"tokenizer {tok['id']}: joint2d needs one joint group per column")
        elif tok["columns"] != 1:
            raise BundleError(f"tokenizer {tok['id']}: {tok['kind']} has one column")
    for gen in manifest["generators"]:
        tok = tokenizers.get(gen["tokenizer"])
        if tok is None:
            raise BundleError(f"generator {gen['id']}: unknown tokenizer {gen['tokenizer']!r}")
        k = tok["codebook_size"]
        specials = gen["special_tokens"]
        expected = {"end": k, "begin": k + 1, "pad": k + 2} if gen["kind"] == "autoregressive" else {"mask": k, "pad": k + 1}
        if specials != expected:
            raise BundleError(f"generator {gen['id']}: special_tokens {specials} != {expected}")
        if gen["kind"] == "autoregressive":
            cache = gen.get("cache")
            if cache is None or cache["length"] != gen["max_tokens"] + 1:
                raise BundleError(f"generator {gen['id']}: cache.length must be max_tokens + 1")
            if "text_onnx" not in gen:
                raise BundleError(f"generator {gen['id']}: an autoregressive generator needs text_onnx")
        else:
            for key in ("cache", "text_onnx"):
                if key in gen:
                    raise BundleError(f"generator {gen['id']}: only autoregressive generators have {key}")


def onnx_roles(manifest: dict):
    """(where, contract role, onnx entry) for every ONNX file the manifest names: the one list of them."""
    yield "text_encoder", "text_encoder", manifest["text_encoder"]["onnx"]
    for tok in manifest["tokenizers"]:
        yield f"tokenizers[{tok['id']}].encoder", "tokenizer_encoder", tok["encoder"]
        yield f"tokenizers[{tok['id']}].decoder", "tokenizer_decoder", tok["decoder"]
    for gen in manifest["generators"]:
        yield f"generators[{gen['id']}].onnx", gen["kind"], gen["onnx"]
        if "text_onnx" in gen:
            yield f"generators[{gen['id']}].text_onnx", "autoregressive_text", gen["text_onnx"]
        if "length_estimator" in gen:
            yield f"generators[{gen['id']}].length_estimator", "length_estimator", gen["length_estimator"]


def _check_file(where: str, path: Path, entry: dict) -> None:
    """Size, then sha256, of one file against its manifest entry, each failure naming the file."""
    if not path.is_file():
        raise BundleError(f"{where}: missing file {entry['file']} (looked for {path})")
    size = path.stat().st_size
    if size != entry["bytes"]:
        how = "truncated, or from another bundle version" if size < entry["bytes"] else "from another bundle version"
        raise BundleError(f"{where}: {entry['file']} is {size} bytes, manifest says {entry['bytes']} ({how}; {path})")
    digest = sha256_file(path)
    if digest != entry["sha256"]:
        raise BundleError(f"{where}: sha256 of {entry['file']} is {digest}, the manifest says {entry['sha256']}: "
                          f"the file is damaged or from another bundle version ({path})")


def _load_graph(where: str, path: Path, entry: dict) -> onnx.ModelProto:
    try:
        return onnx.load(str(path), load_external_data=False)
    except Exception as err:  # protobuf raises its own DecodeError, among others
        raise BundleError(f"{where}: {entry['file']} is not a readable ONNX model ({type(err).__name__}: {err}; {path})") from err


def _read_manifest(bundle_dir: Path) -> dict:
    path = bundle_dir / MANIFEST_NAME
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError as err:
        raise BundleError(f"{path}: no manifest.json in this folder") from err
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise BundleError(f"{path}: is not valid JSON ({err})") from err


def validate_bundle(bundle_dir: str | Path) -> dict:
    """Validate `<bundle_dir>/manifest.json` and every file it names; returns the manifest."""
    bundle_dir = Path(bundle_dir)
    manifest = _read_manifest(bundle_dir)
    try:
        validate_manifest(manifest)
    except BundleError as err:
        raise BundleError(f"{bundle_dir / MANIFEST_NAME}: {err}") from err
    for where, role, entry in onnx_roles(manifest):
        path = bundle_dir / entry["file"]
        _check_file(where, path, entry)
        model = _load_graph(where, path, entry)
        inputs, outputs = graph_io(model)
        for kind, actual, recorded in (("inputs", inputs, entry["inputs"]), ("outputs", outputs, entry["outputs"])):
            if actual != recorded:
                raise BundleError(f"{where}: graph {kind} {actual} differ from the manifest's {recorded}")
        want_in, want_out = CONTRACT_IO[role]
        if [t["name"] for t in inputs] != want_in or [t["name"] for t in outputs] != want_out:
            raise BundleError(f"{where}: I/O names {[t['name'] for t in inputs]} -> {[t['name'] for t in outputs]}"
                              f" differ from the contract {want_in} -> {want_out}")
    tokenizer_dir = bundle_dir / manifest["text_encoder"]["tokenizer_dir"]
    sums = {f["file"]: f for f in manifest["text_encoder"].get("tokenizer_files", [])}
    for name in TOKENIZER_FILE_NAMES:
        if not (tokenizer_dir / name).is_file():
            raise BundleError(f"text_encoder.tokenizer_dir lacks {name} (looked for {tokenizer_dir / name})")
        if name in sums:
            _check_file("text_encoder.tokenizer_files", tokenizer_dir / name, sums[name])
    if "understanding" in manifest:
        _check_file("understanding", bundle_dir / manifest["understanding"]["file"], manifest["understanding"])
    return manifest


def tokenizer_files(bundle_dir: str | Path, tokenizer_dir: str) -> list[dict]:
    """The `text_encoder.tokenizer_files` entries: size and sha256 of the text tokenizer's files as they are now."""
    folder = Path(bundle_dir) / tokenizer_dir
    return [{"file": name, "sha256": sha256_file(folder / name), "bytes": (folder / name).stat().st_size}
            for name in TOKENIZER_FILE_NAMES]


def with_file_sums(bundle_dir: str | Path, manifest: dict) -> dict:
    """The manifest with `text_encoder.tokenizer_files` recorded (after `onnx`, where the schema lists it)."""
    text_encoder = {k: v for k, v in manifest["text_encoder"].items() if k != "tokenizer_files"}
    text_encoder["tokenizer_files"] = tokenizer_files(bundle_dir, text_encoder["tokenizer_dir"])
    return {**manifest, "text_encoder": text_encoder}


def build_manifest(*, id: str, title: str, motion: dict, text_encoder: dict, tokenizers: list[dict],
                   generators: list[dict], provenance: dict, description: str | None = None,
                   fixture: bool | None = None, metrics: dict | None = None) -> dict:
    manifest = {"schema_version": 1, "id": id, "title": title}
    if description is not None:
        manifest["description"] = description
    if fixture is not None:
        manifest["fixture"] = fixture
    manifest.update(skeleton="coco18", motion=motion, text_encoder=text_encoder, tokenizers=tokenizers,
                    generators=generators)
    if metrics is not None:
        manifest["metrics"] = metrics
    manifest["provenance"] = provenance
    validate_manifest(manifest)
    return manifest


def dumps(obj, indent: int = 2, _level: int = 0) -> str:
    """JSON with an indent per object level, but lists of numbers (and lists of those) kept on one line."""
    def flat(value):
        return isinstance(value, list) and all(not isinstance(v, (dict, list)) or flat(v) for v in value)

    pad, inner = " " * (indent * _level), " " * (indent * (_level + 1))
    if isinstance(obj, dict) and obj:
        items = [f"{inner}{json.dumps(k)}: {dumps(v, indent, _level + 1)}" for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, list) and obj and not flat(obj):
        return "[\n" + ",\n".join(inner + dumps(v, indent, _level + 1) for v in obj) + "\n" + pad + "]"
    return json.dumps(obj, separators=(", ", ": "))


def write_manifest(bundle_dir: str | Path, manifest: dict) -> Path:
    """Writes `<bundle_dir>/manifest.json`, recording the text tokenizer files' sums as they are in that folder."""
    manifest = with_file_sums(bundle_dir, manifest)
    validate_manifest(manifest)
    path = Path(bundle_dir) / MANIFEST_NAME
    path.write_text(dumps(manifest) + "\n", encoding="utf-8")
    return path


def add_file_sums(bundle_dir: str | Path) -> Path:
    """Records the tokenizer files' sums in a committed bundle's manifest, changing nothing else (no ONNX re-export)."""
    bundle_dir = Path(bundle_dir)
    return write_manifest(bundle_dir, _read_manifest(bundle_dir))


def main(argv=None) -> None:
    import argparse

    parser = argparse.ArgumentParser(description="Record the text tokenizer files' size and sha256 in bundle manifests "
                                                 "(the ONNX entries already carry theirs), then validate each bundle.")
    parser.add_argument("bundles", nargs="+", help="bundle folders, e.g. ../public/models/bandai")
    args = parser.parse_args(argv)
    for folder in args.bundles:
        path = add_file_sums(folder)
        validate_bundle(folder)
        print(f"{path}: tokenizer files recorded; bundle valid")


if __name__ == "__main__":
    main()
