"""The speed benchmark's FLOPs counter (motionscribe.bench.flops) and plan (motionscribe.bench.plan): exact
counts on small graphs whose arithmetic is worked out by hand, shapes known only at run time included."""
import json

import numpy as np
import onnx
import pytest
from onnx import TensorProto, helper, numpy_helper

from motionscribe.bench import flops, plan
from motionscribe.paths import CONFIG_DIR, MODELS_DIR


def _model(nodes, inputs, outputs, inits):
    graph = helper.make_graph(nodes, "t", inputs, outputs, [numpy_helper.from_array(v, k) for k, v in inits.items()])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    model.ir_version = 8
    return model


def test_counts_matmul_gemm_conv_and_conv_transpose_by_hand():
    f32 = np.float32
    inits = {
        "w": np.ones((4, 5), f32),                      # MatMul [2,3,4] @ [4,5]: 2 * (2*3*5) * 4 = 240
        "shape": np.array([6, 5], np.int64),
        "g": np.ones((5, 7), f32), "c": np.zeros((7,), f32),   # Gemm [6,5] @ [5,7] + C: 2*6*7*5 + 6*7 = 462
        "k": np.ones((3, 2, 3, 3), f32),                # Conv [1,2,8,8], 3x3 pad 1 -> [1,3,8,8]: 2 * 192 * (2*3*3) = 6912
        "kt": np.ones((3, 2, 2), f32),                  # ConvTranspose [1,3,4], stride 2 -> [1,2,8]: 2 * 12 * (2*2) = 96
    }
    nodes = [
        helper.make_node("MatMul", ["x", "w"], ["h"]),
        helper.make_node("Reshape", ["h", "shape"], ["h2"]),      # a shape only known once it runs, for Gemm
        helper.make_node("Gemm", ["h2", "g", "c"], ["y"]),
        helper.make_node("Conv", ["img", "k"], ["z"], pads=[1, 1, 1, 1]),
        helper.make_node("ConvTranspose", ["seq", "kt"], ["u"], strides=[2]),
    ]
    model = _model(nodes, [
        helper.make_tensor_value_info("x", TensorProto.FLOAT, ["a", "b", 4]),
        helper.make_tensor_value_info("img", TensorProto.FLOAT, [1, 2, 8, 8]),
        helper.make_tensor_value_info("seq", TensorProto.FLOAT, [1, 3, 4]),
    ], [helper.make_tensor_value_info(n, TensorProto.FLOAT, None) for n in ("y", "z", "u")], inits)
    counted = flops.count(model, {"x": np.ones((2, 3, 4), f32), "img": np.ones((1, 2, 8, 8), f32),
                                  "seq": np.ones((1, 3, 4), f32)})
    assert counted["by_op"] == {"MatMul": 240, "Gemm": 462, "Conv": 6912, "ConvTranspose": 96}
    assert counted["flops"] == 240 + 462 + 6912 + 96
    assert counted["nodes"] == 4                       # the Reshape is not arithmetic
    assert counted["weight_bytes"] == sum(v.nbytes for v in inits.values())


def test_matmul_nbits_counts_as_the_matmul_it_replaces():
    """The text encoder's matrices are MatMulNBits (B packed, K an attribute): the same FLOPs as the MatMul."""
    from motionscribe.int8_weights import store_int8_matmul, symmetric_int8

    w = np.linspace(-1, 1, 32 * 4, dtype=np.float32).reshape(32, 4)
    model = _model([helper.make_node("MatMul", ["x", "w"], ["y"])],
                   [helper.make_tensor_value_info("x", TensorProto.FLOAT, ["a", 32])],
                   [helper.make_tensor_value_info("y", TensorProto.FLOAT, None)], {"w": w})
    store_int8_matmul(model, "w", *symmetric_int8(w, 1))
    counted = flops.count(model, {"x": np.ones((3, 32), np.float32)})
    assert counted["by_op"] == {"MatMulNBits": 2 * 3 * 4 * 32}


def test_weight_bytes_leave_out_embedding_tables():
    table, w = np.ones((100, 8), np.float32), np.ones((8, 4), np.float32)
    model = _model([helper.make_node("Gather", ["table", "ids"], ["e"]), helper.make_node("MatMul", ["e", "w"], ["y"])],
                   [helper.make_tensor_value_info("ids", TensorProto.INT64, [3])],
                   [helper.make_tensor_value_info("y", TensorProto.FLOAT, None)], {"table": table, "w": w})
    counted = flops.count(model, {"ids": np.array([1, 2, 3], np.int64)})
    assert counted["weight_bytes"] == w.nbytes
    assert counted["flops"] == 2 * 3 * 4 * 8


def test_matmul_counts_follow_the_run_time_batch():
    model = _model([helper.make_node("MatMul", ["x", "w"], ["y"])],
                   [helper.make_tensor_value_info("x", TensorProto.FLOAT, ["B", "M", 8])],
                   [helper.make_tensor_value_info("y", TensorProto.FLOAT, None)], {"w": np.ones((8, 16), np.float32)})
    one = flops.count(model, {"x": np.ones((1, 10, 8), np.float32)})["flops"]
    two = flops.count(model, {"x": np.ones((2, 10, 8), np.float32)})["flops"]
    assert (one, two) == (2 * 10 * 16 * 8, 2 * 2 * 10 * 16 * 8)


def test_matmul_rate_graph_counts_what_it_declares(tmp_path):
    shape = plan.MatMulShape("t", 6, 8, 32, depth=3)
    entry = plan.write_matmul_graph(shape, tmp_path / "mm.onnx")
    counted = flops.count(tmp_path / "mm.onnx", plan.make_feeds(entry["feeds"]))
    assert counted["flops"] == entry["flops"] == 2 * 6 * 8 * 32 * 3


def test_no_rule_for_an_unknown_operator():
    with pytest.raises(ValueError, match="no FLOPs rule"):
        flops.node_flops("Einsum", [(2, 2)], (2, 2))


@pytest.fixture(scope="module")
def manifest():
    return json.loads((MODELS_DIR / "bandai" / "manifest.json").read_text())


def test_plan_calls_each_graph_as_a_request_does(manifest):
    config = json.loads((CONFIG_DIR / "browser_budgets.json").read_text())["bench"]
    cells = {c.key: c for c in plan.cells(manifest, config)}
    ar_id = next(g["id"] for g in manifest["generators"] if g["kind"] == "autoregressive")
    ar = cells[f"{ar_id}/9.8s/guided"]
    calls = plan.graph_calls(manifest, ar, prompt_tokens=7)
    assert ar.tokens == 49 and [c["calls"] for c in calls["tokens"]] == [1, 49]
    assert calls["tokens"][1]["feeds"]["token"]["dims"] == [2, 1]            # guided: cond and uncond rows
    masked = cells["masked_joint2d_c6/9.8s/it18/unguided"]
    calls = plan.graph_calls(manifest, masked, prompt_tokens=7)
    assert [c["calls"] for c in calls["tokens"]] == [18]
    assert calls["tokens"][0]["feeds"]["tokens"]["dims"] == [1, 49, 6]
    assert calls["decode"][0]["feeds"]["tokens"]["dims"] == [1, 49, 6]
    # every duration guided and unguided; the masked iteration sweep at the longest duration only, with the shipped
    shipped = next(g for g in manifest["generators"] if g["kind"] == "masked")["defaults"]["steps"]
    assert sum(c.generator == ar_id for c in cells.values()) == 2 * len(config["seconds"])
    assert sorted({c.iterations for c in cells.values() if c.kind == "masked" and c.seconds == 9.8}) == \
        sorted({*config["masked_iterations"], shipped})
    assert {c.iterations for c in cells.values() if c.kind == "masked" and c.seconds != 9.8} == {shipped}
