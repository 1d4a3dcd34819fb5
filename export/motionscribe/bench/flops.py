"""Arithmetic per graph run, counted from the ONNX graph's own MatMul, Gemm, Conv and ConvTranspose nodes
(MatMulInteger and MatMulNBits, the int8 text encoder's, counted alike) at concrete input shapes.

Shapes behind Reshape and friends are not always known statically, so the counter runs the graph once with
ONNX Runtime (optimisations off, so every node survives) and every operand of those nodes exposed as a graph
output, and reads the shapes that come back. One multiply-add is two FLOPs.
"""
from __future__ import annotations

from collections import defaultdict
from math import prod
from pathlib import Path

import numpy as np
import onnx
import onnx.numpy_helper
import onnxruntime as ort

COUNTED = ("MatMul", "MatMulInteger", "MatMulNBits", "Gemm", "Conv", "ConvTranspose")


def _attribute(node: onnx.NodeProto, name: str, default):
    for attr in node.attribute:
        if attr.name == name:
            return onnx.helper.get_attribute_value(attr)
    return default


def node_flops(op: str, inputs: list[tuple[int, ...]], output: tuple[int, ...], node: onnx.NodeProto | None = None) -> int:
    """FLOPs of one node from its operand shapes (inputs in node order, the first output)."""
    if op in ("MatMul", "MatMulInteger"):
        a = inputs[0]
        k = a[-1] if len(a) >= 1 else 1
        return 2 * prod(output) * k
    if op == "MatMulNBits":                    # B is packed: K is the node's attribute
        return 2 * prod(output) * _attribute(node, "K", 0)
    if op == "Gemm":
        trans_a = _attribute(node, "transA", 0) if node is not None else 0
        a = inputs[0]
        k = a[0] if trans_a else a[1]
        flops = 2 * prod(output) * k
        return flops + (prod(output) if len(inputs) > 2 else 0)
    if op == "Conv":
        weight = inputs[1]                     # [Cout, Cin / group, k...]
        return 2 * prod(output) * prod(weight[1:])
    if op == "ConvTranspose":
        weight = inputs[1]                     # [Cin, Cout / group, k...]
        return 2 * prod(inputs[0]) * prod(weight[1:])
    raise ValueError(f"no FLOPs rule for {op}")


def _value_type(model: onnx.ModelProto, name: str) -> int:
    for value in list(model.graph.value_info) + list(model.graph.input) + list(model.graph.output):
        if value.name == name and value.type.tensor_type.elem_type:
            return value.type.tensor_type.elem_type
    return onnx.TensorProto.FLOAT


def count(model: str | Path | onnx.ModelProto, feeds: dict[str, np.ndarray]) -> dict:
    """{"flops": total, "by_op": {op: flops}, "nodes": counted nodes, "weight_bytes": initialiser bytes but
    embedding tables} for one run of the graph on `feeds`. weight_bytes is what a run reads at least once from memory: against a graph's
    time it gives the weight bandwidth a matrix-vector graph (the AR step) is held to."""
    if not isinstance(model, onnx.ModelProto):
        model = onnx.load(str(model))
    model = onnx.shape_inference.infer_shapes(model)
    initialisers = {init.name: tuple(init.dims) for init in model.graph.initializer}
    counted = [node for node in model.graph.node if node.op_type in COUNTED]
    wanted = {name for node in counted for name in [*node.input[:3], node.output[0]] if name and name not in initialisers}
    present = {out.name for out in model.graph.output}
    graph_inputs = {value.name for value in model.graph.input}
    for name in sorted(wanted - present - graph_inputs):
        model.graph.output.append(onnx.helper.make_tensor_value_info(name, _value_type(model, name), None))
    options = ort.SessionOptions()
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_DISABLE_ALL
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(model.SerializeToString(), options, providers=["CPUExecutionProvider"])
    names = [out.name for out in session.get_outputs()]
    shapes = {name: tuple(value.shape) for name, value in zip(names, session.run(names, feeds))}
    shapes.update({name: tuple(value.shape) for name, value in feeds.items()})
    shapes.update(initialisers)
    by_op: dict[str, int] = {}
    for node in counted:
        ins = [shapes[name] for name in node.input[:3] if name]
        flops = node_flops(node.op_type, ins, shapes[node.output[0]], node)
        by_op[node.op_type] = by_op.get(node.op_type, 0) + flops
    # an embedding table (read by Gather only) passes just the rows a run looks up: not counted
    consumers: dict[str, set[str]] = defaultdict(set)
    for node in model.graph.node:
        for name in node.input:
            consumers[name].add(node.op_type)
    weight_bytes = sum(onnx.numpy_helper.to_array(init).nbytes for init in model.graph.initializer
                       if consumers[init.name] - {"Gather"})
    return {"flops": sum(by_op.values()), "by_op": by_op, "nodes": len(counted), "weight_bytes": int(weight_bytes)}
