"""Weight-only int8: how the browser's ONNX files store large weights, and the same rounding applied to torch
modules so that an evaluation measures the weights the app runs.

A weight is stored as int8 codes with one float32 scale per output channel (symmetric, scale = peak / 127,
codes in [-127, 127]); the graph dequantises it with Cast + Mul on initializers, which onnxruntime (native and
web) constant-folds at session creation. Inference then runs the plain fp32 graph, with no integer kernels,
from a file about a quarter the size. Activations stay fp32.

Two uses:
- the text encoder (text/export.py) rounds and stores the fp32 MiniLM graph's weights directly, its matrices
  as 8-bit MatMulNBits (store_int8_matmul: nothing folded at session creation) and its embedding tables as
  int8 rows gathered before dequantising (store_int8_table);
- a trained model is rounded in torch (round_module_weights) before its export, so evaluations and the
  shipped graphs hold the same values; export then stores every initializer already on such a grid as int8
  (store_rounded_initializers), which changes no value, so it is run on every export: a graph whose weights
  were not rounded keeps them as they are.
"""
from __future__ import annotations

import numpy as np
import onnx
import torch
from onnx import helper, numpy_helper
from torch import nn

# Smaller weights (biases, norms, tiny tables) stay fp32: int8 would save little.
MIN_ELEMENTS = 4096
# Each module kind's output-channel axis in its torch weight.
_OUTPUT_AXIS = {nn.Linear: 0, nn.Embedding: 0, nn.Conv1d: 0, nn.Conv2d: 0,
                nn.ConvTranspose1d: 1, nn.ConvTranspose2d: 1}
# A stored initializer reproduces its float values to this relative error (float rounding of the scale).
STORED_RELATIVE_ERROR = 1e-6


def symmetric_int8(weight: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """int8 codes and float32 scales (broadcastable to weight) with one scale per slice along axis."""
    reduce_axes = tuple(a for a in range(weight.ndim) if a != axis)
    peak = np.abs(weight).max(axis=reduce_axes, keepdims=True)
    scale = np.where(peak > 0, peak / 127.0, 1.0).astype(np.float32)
    codes = np.clip(np.rint(weight / scale), -127, 127).astype(np.int8)
    return codes, scale


def dequantise(codes: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """What the graph's Cast + Mul compute (float32)."""
    return codes.astype(np.float32) * scale


# How a bundle's graphs store the trained weights (bundle config "weights", generation rows "weights").
WEIGHTS = ("fp32", "int8")


def check_weights(weights: str) -> str:
    """`weights` when it is one of WEIGHTS; else a ValueError naming them."""
    if weights not in WEIGHTS:
        raise ValueError(f"weights is one of {', '.join(WEIGHTS)}, not {weights!r}")
    return weights


def round_as_stored(weights: str, *modules: nn.Module | None) -> None:
    """Round `modules` (None skipped) to what a bundle whose weights are `weights` stores: int8 rounds them,
    fp32 leaves them (check_weights refuses anything else)."""
    if check_weights(weights) == "int8":
        for module in modules:
            if module is not None:
                round_module_weights(module)


def round_module_weights(module: nn.Module, min_elements: int | None = None) -> int:
    """Round, in place, every Linear / Embedding / Conv / ConvTranspose weight of at least min_elements
    (default MIN_ELEMENTS) to its int8 values (per output channel); returns how many weights were rounded."""
    min_elements = MIN_ELEMENTS if min_elements is None else min_elements
    rounded = 0
    for sub in module.modules():
        axis = _OUTPUT_AXIS.get(type(sub))
        weight = getattr(sub, "weight", None)
        if axis is None or weight is None or weight.numel() < min_elements:
            continue
        values = weight.detach().cpu().numpy()
        with torch.no_grad():
            weight.copy_(torch.from_numpy(dequantise(*symmetric_int8(values, axis))))
        rounded += 1
    return rounded


def _swap_initializer(graph: onnx.GraphProto, name: str, stored: dict[str, np.ndarray]) -> None:
    """Initializer `name` out; one `<name>_<suffix>` in for each of `stored` (suffix -> array), in its order."""
    graph.initializer.remove(next(init for init in graph.initializer if init.name == name))
    graph.initializer.extend([numpy_helper.from_array(array, f"{name}_{suffix}") for suffix, array in stored.items()])


def store_int8(graph: onnx.GraphProto, name: str, codes: np.ndarray, scale: np.ndarray) -> list[onnx.NodeProto]:
    """Replace initializer `name` by its int8 codes and scales; returns the Cast + Mul nodes that rebuild it
    under its old name (the caller puts them before the nodes that read it)."""
    _swap_initializer(graph, name, {"int8": codes, "scale": scale})
    return [helper.make_node("Cast", [f"{name}_int8"], [f"{name}_cast"], to=onnx.TensorProto.FLOAT, name=f"{name}_Cast"),
            helper.make_node("Mul", [f"{name}_cast", f"{name}_scale"], [name], name=f"{name}_Dequantise")]


def store_int8_table(graph: onnx.GraphProto, name: str, codes: np.ndarray, scale: np.ndarray) -> None:
    """Replace lookup table `name` (read only by Gather on axis 0; scale [rows, 1]) by its int8 codes and
    scales, each Gather now fetching the rows' codes and scales and dequantising just those. Same values as
    store_int8's Cast + Mul, but nothing to constant-fold: folding would rebuild the whole float32 table at
    session creation (MiniLM's word table, 30522 x 384, was about half its text encoder's creation time)."""
    readers = [node for node in graph.node if name in node.input]
    axis_zero = lambda node: all(helper.get_attribute_value(a) == 0 for a in node.attribute if a.name == "axis")
    if scale.shape != (codes.shape[0], 1) or not all(
            node.op_type == "Gather" and list(node.input).index(name) == 0 and axis_zero(node) for node in readers):
        raise ValueError(f"{name}: a row-scaled table read only by Gather on axis 0 can gather before dequantising")
    _swap_initializer(graph, name, {"int8": codes, "scale": scale})
    nodes = list(graph.node)
    del graph.node[:]
    for node in nodes:
        if node not in readers:
            graph.node.append(node)
            continue
        rows, out = node.input[1], node.output[0]
        graph.node.extend([
            helper.make_node("Gather", [f"{name}_int8", rows], [f"{out}_int8"], axis=0, name=f"{node.name}_codes"),
            helper.make_node("Gather", [f"{name}_scale", rows], [f"{out}_scale"], axis=0, name=f"{node.name}_scales"),
            helper.make_node("Cast", [f"{out}_int8"], [f"{out}_cast"], to=onnx.TensorProto.FLOAT, name=f"{node.name}_Cast"),
            helper.make_node("Mul", [f"{out}_cast", f"{out}_scale"], [out], name=f"{node.name}_Dequantise")])


MATMUL_NBITS_DOMAIN = "com.microsoft"
NBITS_ZERO_POINT = 128          # MatMulNBits' default zero point at 8 bits: stored byte = code + 128


def nbits_block(k: int, largest: int = 128) -> int:
    """The largest power-of-two block size in 16..largest that divides k (MatMulNBits quantises along K in blocks)."""
    block = largest
    while block >= 16:
        if k % block == 0:
            return block
        block //= 2
    raise ValueError(f"no MatMulNBits block size in 16..{largest} divides K = {k}")


def store_int8_matmul(model: onnx.ModelProto, name: str, codes: np.ndarray, scale: np.ndarray) -> None:
    """Replace MatMul weight `name` (B [K, N], read only as MatMul input 1; scale [1, N]) by onnxruntime's
    MatMulNBits at 8 bits: each stored byte is code + 128 (its default zero point) and every block of a column
    carries that column's scale, so the weights are store_int8's values exactly, computed in float32
    (accuracy_level 1). Unlike Cast + Mul there is nothing to constant-fold: session creation builds no float32
    matrices, at the price of dequantising blocks on every run (docs/evaluation.md measures both)."""
    graph = model.graph
    readers = [node for node in graph.node if name in node.input]
    k, n = codes.shape
    if scale.shape != (1, n) or not all(node.op_type == "MatMul" and list(node.input).index(name) == 1 for node in readers):
        raise ValueError(f"{name}: a column-scaled weight read only as MatMul's B can be stored as MatMulNBits")
    block = nbits_block(k)
    stored = (codes.astype(np.int16).T + NBITS_ZERO_POINT).astype(np.uint8).reshape(n, k // block, block)
    scales = np.repeat(scale.reshape(n, 1), k // block, 1).reshape(-1).astype(np.float32)
    _swap_initializer(graph, name, {"nbits": stored, "nbits_scale": scales})
    for node in readers:
        replacement = helper.make_node("MatMulNBits", [node.input[0], f"{name}_nbits", f"{name}_nbits_scale"],
                                       list(node.output), name=f"{node.name}_nbits", domain=MATMUL_NBITS_DOMAIN,
                                       K=k, N=n, bits=8, block_size=block, accuracy_level=1)
        graph.node.insert(list(graph.node).index(node), replacement)
        graph.node.remove(node)
    if not any(o.domain == MATMUL_NBITS_DOMAIN for o in model.opset_import):
        model.opset_import.append(helper.make_opsetid(MATMUL_NBITS_DOMAIN, 1))


def prepend_nodes(graph: onnx.GraphProto, nodes: list[onnx.NodeProto]) -> None:
    """Dequantisation first keeps the node list topologically sorted."""
    kept = list(graph.node)
    del graph.node[:]
    graph.node.extend(nodes + kept)


def _grid_axis(values: np.ndarray) -> tuple[int, np.ndarray, np.ndarray] | None:
    """(axis, codes, scale) when values already are symmetric int8 values along one axis, else None."""
    for axis in range(values.ndim):
        codes, scale = symmetric_int8(values, axis)
        rebuilt = dequantise(codes, scale)
        if np.all(np.abs(rebuilt - values) <= STORED_RELATIVE_ERROR * np.abs(values)):
            return axis, codes, scale
    return None


def store_rounded_initializers(model: onnx.ModelProto, min_elements: int | None = None) -> int:
    """Store as int8 every float32 initializer (2-D or more, at least min_elements, default MIN_ELEMENTS) whose
    values lie on a per-channel int8 grid (round_module_weights' output, transposed or not by the exporter);
    returns how many."""
    min_elements = MIN_ELEMENTS if min_elements is None else min_elements
    graph = model.graph
    nodes = []
    for init in list(graph.initializer):
        if init.data_type != onnx.TensorProto.FLOAT or len(init.dims) < 2 or np.prod(init.dims) < min_elements:
            continue
        found = _grid_axis(numpy_helper.to_array(init))
        if found is not None:
            nodes += store_int8(graph, init.name, found[1], found[2])
    if nodes:
        prepend_nodes(graph, nodes)
    return len(nodes) // 2
