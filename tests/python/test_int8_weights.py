"""Weight-only int8 (motionscribe.int8_weights): torch rounding, lossless storage in exported graphs, and a
bundle built with "weights": "int8" holding exactly the rounded model."""
import numpy as np
import onnx
import pytest
import torch
from torch import nn

from motionscribe import int8_weights, onnx_export
from motionscribe.bundle import BundleError, build_bundle
from motionscribe.checkpoints import load_tokenizer
from motionscribe.int8_weights import round_module_weights, store_rounded_initializers, symmetric_int8
from test_bundle import workspace  # noqa: F401  (the tiny trained-bundle fixture)

torch.set_num_threads(1)


def _net(seed=0):
    torch.manual_seed(seed)
    return nn.Sequential(nn.Linear(96, 128), nn.GELU(), nn.Linear(128, 64), nn.LayerNorm(64)).eval()


def _channel_codes(weight: np.ndarray, axis: int) -> np.ndarray:
    codes, scale = symmetric_int8(weight, axis)
    return codes.astype(np.float32) * scale


def test_rounding_puts_each_output_channel_on_its_int8_grid_and_is_idempotent():
    torch.manual_seed(1)
    net = nn.ModuleDict({"linear": nn.Linear(80, 96), "conv": nn.Conv2d(16, 32, 3),
                         "up": nn.ConvTranspose2d(32, 24, (4, 3)), "small": nn.Linear(8, 8)})
    before = {k: m.weight.detach().clone() for k, m in net.items()}
    assert round_module_weights(net) == 3                          # "small" (64 weights) stays fp32
    assert torch.equal(net["small"].weight, before["small"])
    for key, axis in (("linear", 0), ("conv", 0), ("up", 1)):
        weight = net[key].weight.detach().numpy()
        assert not np.array_equal(weight, before[key].numpy())
        np.testing.assert_array_equal(weight, _channel_codes(weight, axis))   # already on the grid
        moved = np.abs(weight - before[key].numpy()).max()
        assert 0 < moved <= np.abs(before[key].numpy()).max() / 127 / 2 + 1e-7  # half a step at most
        # each output channel has at most 255 distinct values, its peak at code +-127
        channel = np.moveaxis(weight, axis, 0)[0]
        assert len(np.unique(channel)) <= 255
    again = {k: m.weight.detach().clone() for k, m in net.items()}
    round_module_weights(net)
    assert all(torch.equal(net[k].weight, again[k]) for k in net)


def _export(net, path):
    torch.onnx.export(net, (torch.zeros(2, 96),), str(path), input_names=["x"], output_names=["y"],
                      dynamic_axes={"x": {0: "B"}, "y": {0: "B"}}, opset_version=17, dynamo=False)
    return onnx.load(str(path))


def test_storing_changes_no_value_and_leaves_unrounded_graphs_alone(tmp_path):
    x = np.random.default_rng(0).normal(0, 1, (5, 96)).astype(np.float32)

    plain = _export(_net(), tmp_path / "plain.onnx")
    assert store_rounded_initializers(plain) == 0                  # float weights are not on any grid

    net = _net()
    round_module_weights(net)
    model = _export(net, tmp_path / "rounded.onnx")
    assert store_rounded_initializers(model) == 2
    onnx.checker.check_model(model)
    kinds = {init.name: init.data_type for init in model.graph.initializer}
    assert sum(t == onnx.TensorProto.INT8 for t in kinds.values()) == 2
    onnx.save(model, str(tmp_path / "stored.onnx"))
    assert (tmp_path / "stored.onnx").stat().st_size < (tmp_path / "rounded.onnx").stat().st_size / 3
    (want,) = onnx_export.session(tmp_path / "rounded.onnx").run(None, {"x": x})
    (got,) = onnx_export.session(tmp_path / "stored.onnx").run(None, {"x": x})
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-5)
    with torch.no_grad():
        np.testing.assert_allclose(got, net(torch.from_numpy(x)).numpy(), rtol=0, atol=1e-4)


def test_a_grid_found_on_a_transposed_weight_reproduces_it():
    net = _net()
    round_module_weights(net)
    weight_t = net[0].weight.detach().numpy().T.copy()              # what a MatMul initializer holds
    axis, codes, scale = int8_weights._grid_axis(weight_t)
    assert axis == 1 and codes.dtype == np.int8
    np.testing.assert_allclose(int8_weights.dequantise(codes, scale), weight_t,
                               rtol=int8_weights.STORED_RELATIVE_ERROR, atol=0)


def test_an_int8_bundle_stores_int8_and_decodes_as_the_rounded_tokenizer(workspace, monkeypatch):
    ws = workspace
    monkeypatch.setattr(int8_weights, "MIN_ELEMENTS", 1000)       # the tiny tokenizer's convs hold 1-3k weights
    fp32 = build_bundle(ws["config"], ws["out"])
    fp32_bytes = {t["id"]: t["decoder"]["bytes"] for t in fp32["tokenizers"]}
    int8_out = ws["out"].parent / "tiny_int8"
    manifest = build_bundle({**ws["config"], "weights": "int8"}, int8_out)
    assert "stored as int8" in manifest["provenance"]["notes"]
    entry = next(t for t in manifest["tokenizers"] if t["id"] == "conv2d")
    assert entry["decoder"]["bytes"] < fp32_bytes["conv2d"] / 2
    graph = onnx.load(str(int8_out / entry["decoder"]["file"])).graph
    assert any(init.data_type == onnx.TensorProto.INT8 for init in graph.initializer)

    vq, _ = load_tokenizer(ws["config"]["tokenizers"][0]["checkpoint"])
    assert round_module_weights(vq) > 0
    shape = (2, 5) if entry["columns"] == 1 else (2, 5, entry["columns"])
    tokens = np.random.default_rng(3).integers(0, entry["codebook_size"], shape).astype(np.int64)
    (got,) = onnx_export.session(int8_out / entry["decoder"]["file"]).run(None, {"tokens": tokens})
    with torch.no_grad():
        want = vq.decode(torch.from_numpy(tokens)).numpy()
    np.testing.assert_allclose(got, want, atol=1e-4, rtol=0)

    with pytest.raises(BundleError, match="weights is one of fp32, int8"):
        build_bundle({**ws["config"], "weights": "int4"}, int8_out)


def test_four_bit_blocks_hold_sixteen_levels_per_block_within_half_a_step():
    from motionscribe.eval.text_bits import symmetric_4bit_blocks

    weight = np.random.default_rng(4).normal(0, 1, (6, 64)).astype(np.float32)
    rounded = symmetric_4bit_blocks(weight, block=32)
    for row in range(6):
        for start in (0, 32):
            block, original = rounded[row, start:start + 32], weight[row, start:start + 32]
            step = np.abs(original).max() / 7
            assert len(np.unique(block)) <= 16
            assert np.abs(block - original).max() <= step / 2 + 1e-6
            np.testing.assert_allclose(np.abs(block).max(), np.abs(original).max(), rtol=1e-6)


def _lookup_graph(table: np.ndarray, stored_as_table: bool) -> onnx.ModelProto:
    """ids [B, L] -> rows of `table`, the table stored as int8 either way."""
    from onnx import helper, numpy_helper

    graph = helper.make_graph(
        [helper.make_node("Gather", ["table", "ids"], ["rows"], axis=0, name="lookup")], "lookup",
        [helper.make_tensor_value_info("ids", onnx.TensorProto.INT64, ["B", "L"])],
        [helper.make_tensor_value_info("rows", onnx.TensorProto.FLOAT, ["B", "L", table.shape[1]])],
        [numpy_helper.from_array(table, "table")])
    codes, scale = symmetric_int8(table, 0)
    if stored_as_table:
        int8_weights.store_int8_table(graph, "table", codes, scale)
    else:
        int8_weights.prepend_nodes(graph, int8_weights.store_int8(graph, "table", codes, scale))
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    onnx.checker.check_model(model)
    return model


def _run_optimised(tmp_path, name, model, feeds, size):
    """The model's only output on feeds, and the names of the float32 initializers of `size` values left in the
    graph onnxruntime optimised it into (a float32 copy of an int8 weight, folded at session creation)."""
    import onnxruntime as ort
    from onnx import numpy_helper

    path = tmp_path / f"{name}.onnx"
    onnx.save(model, str(path))
    options = ort.SessionOptions()
    options.optimized_model_filepath = str(tmp_path / f"optimised_{name}.onnx")
    (output,) = ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"]).run(None, feeds)
    optimised = onnx.load(options.optimized_model_filepath)
    return output, [i.name for i in optimised.graph.initializer
                    if i.data_type == onnx.TensorProto.FLOAT and numpy_helper.to_array(i).size == size]


def test_a_table_gathers_its_int8_rows_and_nothing_rebuilds_it_as_float(tmp_path):
    """store_int8_table gives store_int8's values exactly, and onnxruntime's optimised graph keeps the table
    int8 (store_int8's Cast + Mul is folded into a float32 table at session creation)."""
    table = np.random.default_rng(0).normal(0, 1, (300, 16)).astype(np.float32)
    ids = np.array([[0, 5, 299, 5]], np.int64)
    outputs, float_tables = zip(*(_run_optimised(tmp_path, f"table_{stored_as_table}", _lookup_graph(table, stored_as_table),
                                                 {"ids": ids}, table.size) for stored_as_table in (False, True)))
    np.testing.assert_array_equal(outputs[0], outputs[1])
    np.testing.assert_allclose(outputs[1][0], table[ids[0]], atol=np.abs(table).max() / 127)
    assert float_tables[0] and not float_tables[1]


def test_a_table_read_by_anything_but_a_row_gather_is_refused():
    from onnx import helper, numpy_helper

    table = np.ones((8, 4), np.float32)
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["x", "table"], ["y"])], "matmul",
        [helper.make_tensor_value_info("x", onnx.TensorProto.FLOAT, [1, 8])],
        [helper.make_tensor_value_info("y", onnx.TensorProto.FLOAT, [1, 4])], [numpy_helper.from_array(table, "table")])
    with pytest.raises(ValueError, match="read only by Gather on axis 0"):
        int8_weights.store_int8_table(graph, "table", *symmetric_int8(table, 0))


def _matmul_model(weight: np.ndarray, as_nbits: bool) -> onnx.ModelProto:
    from onnx import helper, numpy_helper

    k, n = weight.shape
    graph = helper.make_graph(
        [helper.make_node("MatMul", ["x", "w"], ["y"], name="project")], "project",
        [helper.make_tensor_value_info("x", onnx.TensorProto.FLOAT, ["B", "L", k])],
        [helper.make_tensor_value_info("y", onnx.TensorProto.FLOAT, ["B", "L", n])], [numpy_helper.from_array(weight, "w")])
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 17)])
    codes, scale = symmetric_int8(weight, 1)
    if as_nbits:
        int8_weights.store_int8_matmul(model, "w", codes, scale)
    else:
        int8_weights.prepend_nodes(model.graph, int8_weights.store_int8(model.graph, "w", codes, scale))
    onnx.checker.check_model(model)
    return model


def test_a_matmul_weight_as_nbits_computes_the_int8_values_and_nothing_rebuilds_it_as_float(tmp_path):
    """store_int8_matmul's MatMulNBits gives store_int8's MatMul (float32 sums in another order), and
    onnxruntime's optimised graph keeps it 8-bit, where store_int8's Cast + Mul is folded into a float32 matrix."""
    rng = np.random.default_rng(1)
    weight = rng.normal(0, 1, (384, 40)).astype(np.float32)             # K = 384: blocks of 128
    x = rng.normal(0, 1, (2, 3, 384)).astype(np.float32)
    outputs, float_matrices = zip(*(_run_optimised(tmp_path, f"matmul_{as_nbits}", _matmul_model(weight, as_nbits),
                                                   {"x": x}, weight.size) for as_nbits in (False, True)))
    np.testing.assert_allclose(outputs[1], outputs[0], rtol=1e-5, atol=1e-4)
    np.testing.assert_allclose(outputs[1], x @ int8_weights.dequantise(*symmetric_int8(weight, 1)), rtol=1e-4, atol=1e-3)
    assert float_matrices[0] and not float_matrices[1]


def test_nbits_blocks_divide_k_and_other_readers_are_refused():
    assert [int8_weights.nbits_block(k) for k in (384, 1536, 48, 16)] == [128, 128, 16, 16]
    with pytest.raises(ValueError, match="no MatMulNBits block size"):
        int8_weights.nbits_block(40)
    model = _matmul_model(np.ones((32, 4), np.float32), as_nbits=False)   # w is now read by a Cast, not a MatMul
    with pytest.raises(ValueError, match="read only as MatMul's B"):
        int8_weights.store_int8_matmul(model, "w_int8", *symmetric_int8(np.ones((32, 4), np.float32), 1))
