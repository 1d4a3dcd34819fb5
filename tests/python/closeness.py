"""Value comparison of golden JSON documents: integers and strings exactly, float32 tensors within FLOAT_TOL.

Float results (a codebook built from data, ORT's kernels) differ in the last bits between CPUs, so goldens
written on one machine are compared by value on another.
"""
import numpy as np
import pytest

FLOAT_TOL = dict(rtol=1e-5, atol=1e-6)


def assert_close_json(expected, actual, path=""):
    if isinstance(expected, dict) and expected.get("dtype") == "float32" and "data" in expected:
        assert expected["shape"] == actual["shape"], path
        np.testing.assert_allclose(actual["data"], expected["data"], **FLOAT_TOL, err_msg=path)
    elif isinstance(expected, dict):
        assert expected.keys() == actual.keys(), path
        for key in expected:
            assert_close_json(expected[key], actual[key], f"{path}/{key}")
    elif isinstance(expected, list):
        assert len(expected) == len(actual), path
        for i, (e, a) in enumerate(zip(expected, actual)):
            assert_close_json(e, a, f"{path}[{i}]")
    elif isinstance(expected, float):
        assert actual == pytest.approx(expected, rel=1e-5, abs=1e-6), path
    else:
        assert expected == actual, path


