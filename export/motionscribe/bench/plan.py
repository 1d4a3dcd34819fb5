"""What the speed benchmark measures, in one place for the native side and the browser side: the request
cells (generator, seconds, masked iterations, guided or not), the graph calls each request makes with their
input shapes, and the MatMul-only graphs that measure the runtime's matrix-multiply rate.

Feeds are written as specs ({dtype, dims, fill}) rather than arrays, so the browser builds the same inputs
(e2e/bench-generation.spec.ts reads this plan from the native results file)."""
from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import onnx
import onnx.numpy_helper
from onnx import TensorProto, helper

from ..api import token_count_for_seconds


@dataclass(frozen=True)
class Cell:
    """One request configuration: timed as a whole request, and counted in graph calls."""
    generator: str
    kind: str
    seconds: float
    tokens: int
    iterations: int | None     # masked decoding iterations; None for the autoregressive generator
    guidance: float            # 1 = unguided (batch of 1)

    @property
    def guided(self) -> bool:
        return self.guidance != 1

    @property
    def key(self) -> str:
        its = f"/it{self.iterations}" if self.iterations is not None else ""
        return f"{self.generator}/{self.seconds:g}s{its}/{'guided' if self.guided else 'unguided'}"


def cells(manifest: dict, config: dict) -> list[Cell]:
    """Every generator at every duration, guided (its default scale) and unguided, masked ones at their
    shipped iterations; the masked iteration sweep at the longest duration only (it scales the same way)."""
    fps = manifest["motion"]["fps"]
    out = []
    for gen in manifest["generators"]:
        downsample = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])["downsample"]
        shipped = gen["defaults"].get("steps")
        guided = gen["defaults"]["guidance_scale"]
        for seconds in config["seconds"]:
            n = token_count_for_seconds(seconds, fps, downsample, gen["max_tokens"])
            if gen["kind"] != "masked":
                sweep = [None]
            elif seconds == max(config["seconds"]):     # the sweep always holds the shipped iterations the budgets read
                sweep = sorted({*config["masked_iterations"], shipped})
            else:
                sweep = [shipped]
            for iterations in sweep:
                for guidance in (guided, 1.0):
                    out.append(Cell(gen["id"], gen["kind"], seconds, n, iterations, guidance))
    return out


def _feed(dtype: str, dims: list[int], fill) -> dict:
    return {"dtype": dtype, "dims": [int(d) for d in dims], "fill": fill}


def graph_calls(manifest: dict, cell: Cell, prompt_tokens: int) -> dict[str, list[dict]]:
    """The graph runs of one request, by stage: {stage: [{graph, file, feeds, calls}]}. File paths are
    relative to the bundle folder."""
    gen = next(g for g in manifest["generators"] if g["id"] == cell.generator)
    tok = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])
    te = manifest["text_encoder"]
    L, H, B, n = prompt_tokens, te["hidden_size"], 2 if cell.guided else 1, cell.tokens
    ids = {"fill": "ids", "modulo": tok["codebook_size"]}
    text = [{"graph": "text_encoder", "file": te["onnx"]["file"], "calls": 1, "feeds": {
        "input_ids": _feed("int64", [1, L], {"fill": "ids", "modulo": 1000}),
        "attention_mask": _feed("int64", [1, L], 1)}}]
    text_states = {"text_states": _feed("float32", [B, L, H], "randn"), "text_mask": _feed("int64", [B, L], 1)}
    if gen["kind"] == "autoregressive":
        c = gen["cache"]
        memory = [c["layers"], B, c["heads"], 1 + L, c["head_dim"]]
        cache = [c["layers"], B, c["heads"], c["length"], c["head_dim"]]
        tokens = [
            {"graph": f"{gen['id']}_text", "file": gen["text_onnx"]["file"], "calls": 1, "feeds": text_states},
            {"graph": f"{gen['id']}_step", "file": gen["onnx"]["file"], "calls": n, "feeds": {
                "token": _feed("int64", [B, 1], gen["special_tokens"]["begin"]),
                "step": _feed("int64", [1], n // 2),
                "cross_k": _feed("float32", memory, "randn"), "cross_v": _feed("float32", memory, "randn"),
                "memory_bias": _feed("float32", [B, 1, 1, 1 + L], 0),
                "cache_k": _feed("float32", cache, "randn"), "cache_v": _feed("float32", cache, "randn")}},
        ]
        decode_dims = [1, n]
    else:
        tokens = [{"graph": gen["id"], "file": gen["onnx"]["file"], "calls": cell.iterations, "feeds": {
            "tokens": _feed("int64", [B, n, tok["columns"]], ids), **text_states}}]
        decode_dims = [1, n, tok["columns"]]
    decode = [{"graph": f"{tok['id']}_decoder", "file": tok["decoder"]["file"], "calls": 1,
               "feeds": {"tokens": _feed("int64", decode_dims, ids)}}]
    return {"text": text, "tokens": tokens, "decode": decode}


def graph_key(call: dict) -> str:
    """One graph at one set of input shapes."""
    dims = ";".join(f"{name}={'x'.join(map(str, f['dims']))}" for name, f in sorted(call["feeds"].items()))
    return f"{call['graph']}[{dims}]"


def make_feeds(feeds: dict, seed: int = 0) -> dict[str, np.ndarray]:
    """Arrays for a feed spec; the browser's makeFeeds builds the same shapes (values need not match)."""
    rng = np.random.default_rng(seed)
    out = {}
    for name, spec in feeds.items():
        dims, fill = spec["dims"], spec["fill"]
        dtype = np.int64 if spec["dtype"] == "int64" else np.float32
        if fill == "randn":
            out[name] = (rng.standard_normal(dims) * 0.1).astype(dtype)
        elif isinstance(fill, dict):
            out[name] = (np.arange(int(np.prod(dims))) * 7 % fill["modulo"]).reshape(dims).astype(dtype)
        else:
            out[name] = np.full(dims, fill, dtype)
    return out


@dataclass(frozen=True)
class MatMulShape:
    """A chain of `depth` MatMuls [M, K] @ [K, N] @ [N, K] ...: a transformer block's feed-forward shapes."""
    name: str
    m: int
    k: int
    n: int
    depth: int = 8

    @property
    def flops(self) -> int:
        return 2 * self.m * self.k * self.n * self.depth


def matmul_shapes(manifest: dict) -> list[MatMulShape]:
    """The generators' feed-forward shapes (d_model from the step graph's cache, masked rows B*N*C) and one
    large square-ish shape, to see how close each gets to the runtime's best rate."""
    shapes = []
    for gen in manifest["generators"]:
        tok = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])
        if gen["kind"] == "autoregressive":
            d = gen["cache"]["heads"] * gen["cache"]["head_dim"]
            shapes.append(MatMulShape(f"{gen['id']} step FFN (2 rows)", 2, d, 4 * d))
    masked = [g for g in manifest["generators"] if g["kind"] == "masked"]
    for gen in masked:
        tok = next(t for t in manifest["tokenizers"] if t["id"] == gen["tokenizer"])
        rows = 2 * gen["max_tokens"] * tok["columns"]
        shapes.append(MatMulShape(f"{gen['id']} FFN ({rows} rows, d 128)", rows, 128, 512))
    shapes.append(MatMulShape("large (512 x 512 x 512)", 512, 512, 512))
    return shapes


def write_matmul_graph(shape: MatMulShape, path: Path) -> dict:
    """A MatMul-only ONNX graph (weights as initialisers, as in the models); its plan entry."""
    rng = np.random.default_rng(1)
    nodes, inits, current = [], [], "x"
    for i in range(shape.depth):
        rows, cols = (shape.k, shape.n) if i % 2 == 0 else (shape.n, shape.k)
        weight = (rng.standard_normal((rows, cols)) / np.sqrt(rows)).astype(np.float32)
        inits.append(onnx.numpy_helper.from_array(weight, f"w{i}"))
        out = "y" if i == shape.depth - 1 else f"h{i}"
        nodes.append(helper.make_node("MatMul", [current, f"w{i}"], [out]))
        current = out
    last = shape.k if shape.depth % 2 == 0 else shape.n
    graph = helper.make_graph(nodes, "matmul_rate", [helper.make_tensor_value_info("x", TensorProto.FLOAT, [shape.m, shape.k])],
                              [helper.make_tensor_value_info("y", TensorProto.FLOAT, [shape.m, last])], inits)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    path.parent.mkdir(parents=True, exist_ok=True)
    onnx.save(model, str(path))
    return {**asdict(shape), "flops": shape.flops, "weight_bytes": sum(init.nbytes for init in map(onnx.numpy_helper.to_array, inits)),
            "file": path.name,
            "feeds": {"x": _feed("float32", [shape.m, shape.k], "randn")}}
