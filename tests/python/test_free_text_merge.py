"""free_text --merge (motionscribe.eval.free_text.merge_rows): rows run now replace their earlier results, the
others are kept in config order, and a row the config no longer names is dropped instead of stopping the run."""
from motionscribe.eval.free_text import merge_rows


def test_merge_keeps_config_rows_in_order_and_drops_the_rest():
    previous = {"created": "2026-12-01", "rows": [{"key": "a", "v": 0}, {"key": "gone", "v": 0}, {"key": "c", "v": 0}]}
    merged = merge_rows([{"key": "b", "v": 1}, {"key": "a", "v": 1}], previous, ["a", "b", "c"])
    assert [(r["key"], r["v"]) for r in merged["rows"]] == [("a", 1), ("b", 1), ("c", 0)]
    assert merged["dropped_rows"] == ["gone"] and merged["merged_rows_from"] == ["2026-12-01"]


def test_a_merge_that_replaces_every_row_comes_from_no_earlier_run():
    previous = {"created": "2026-12-01", "merged_rows_from": ["2026-11-01"], "rows": [{"key": "a"}]}
    merged = merge_rows([{"key": "a"}], previous, ["a"])
    assert merged == {"rows": [{"key": "a"}], "dropped_rows": [], "merged_rows_from": []}
