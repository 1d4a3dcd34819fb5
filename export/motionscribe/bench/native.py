"""The speed benchmark's native phase (issue 20), run first by `npm run bench:browser`:

    cd export && uv run python -m motionscribe.bench.native --work /tmp/motionscribe-bench

In a fixed order, at each thread count of export/configs/browser_budgets.json: the MatMul rate of native ONNX
Runtime and of torch on MatMul-only graphs; every graph a request runs, alone, at the request's shapes; then
every request cell (motionscribe.bench.plan) as the Python API runs it (the contract sampler over ONNX
Runtime sessions) and over the torch modules the graphs are exported from (checkpoints read by
motionscribe.checkpoints); and the tokenizer study's decoders alone (motionscribe.bench.decoders). It also
counts each graph's FLOPs (motionscribe.bench.flops), profiles each graph by operator type, and prints the
host's CPU speed probe (scripts/bench-probe.mjs, the loop the page runs) before and after. Everything goes to <work>/native.json, with the plan and the MatMul graphs the browser
phase (e2e/bench-generation.spec.ts) then measures the same way, and folds into export/results/browser_speed.json.
"""
from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import subprocess
import tempfile
from collections import defaultdict
from pathlib import Path
from statistics import median
from time import perf_counter

import numpy as np
import onnxruntime as ort
import torch

from .. import checkpoints, sampling, step_functions
from ..api import Bundle
from ..paths import CONFIG_DIR, EXPORT_DIR, MODELS_DIR, REPO_ROOT
from ..sampling import SamplerSettings
from . import decoders, flops, plan

BUDGETS = CONFIG_DIR / "browser_budgets.json"
BUNDLE_CONFIG = CONFIG_DIR / "bundle_bandai.json"


def speed_probe() -> float:
    """The page's probe loop, run by Node (V8, as in the page): ms, lower is faster."""
    out = subprocess.run(["node", str(REPO_ROOT / "scripts" / "bench-probe.mjs")], capture_output=True, text=True, check=True)
    return float(out.stdout.strip())


def ort_session(path: Path, threads: int, profile: str | None = None) -> ort.InferenceSession:
    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    if profile:
        options.enable_profiling = True
        options.profile_file_prefix = profile
    return ort.InferenceSession(str(path), options, providers=["CPUExecutionProvider"])


class Runs:
    """Runs counted as the browser phase counts them: `runs`, or fewer (at least `min_runs`) when a cell
    passes `cap_s` seconds; one untimed warm-up first."""

    def __init__(self, runs: int, min_runs: int, cap_s: float):
        self.runs, self.min_runs, self.cap_s = runs, min_runs, cap_s

    def __call__(self, fn) -> list:
        fn()
        out, start = [], perf_counter()
        while len(out) < self.runs and (len(out) < self.min_runs or perf_counter() - start < self.cap_s):
            out.append(fn())
        return out


def time_graph(path: Path, feed_spec: dict, threads: int, runs: Runs) -> dict:
    """One graph alone through native ONNX Runtime: median and spread of its runs."""
    session = ort_session(path, threads)
    feeds = plan.make_feeds(feed_spec)
    times = runs(timed(lambda: session.run(None, feeds)))
    return {"median_ms": round(median(times), 3), "p10_ms": round(float(np.percentile(times, 10)), 3),
            "p90_ms": round(float(np.percentile(times, 90)), 3), "runs": len(times)}


def timed(fn):
    def run():
        t = perf_counter()
        fn()
        return (perf_counter() - t) * 1000
    return run


class ThreadedBundle(Bundle):
    """The Python API's bundle with its ONNX Runtime sessions at `threads` threads (the API's own use 1)."""

    def __init__(self, folder: Path, threads: int):
        super().__init__(folder)
        self.threads = threads

    def session(self, entry: dict):
        if entry["file"] not in self._sessions:
            self._sessions[entry["file"]] = ort_session(self.folder / entry["file"], self.threads)
        return self._sessions[entry["file"]]


def settings_of(manifest: dict, cell: plan.Cell) -> SamplerSettings:
    gen = next(g for g in manifest["generators"] if g["id"] == cell.generator)
    overrides = {"guidance_scale": cell.guidance, **({"steps": cell.iterations} if cell.iterations else {})}
    return SamplerSettings.from_defaults(gen["defaults"], **overrides)


def ort_request(bundle: ThreadedBundle, cell: plan.Cell, prompt: str, seeds):
    gen = bundle.generator(cell.generator)
    settings = settings_of(bundle.manifest, cell)

    def run():
        t0 = perf_counter()
        text = bundle.encode_text(prompt)
        t1 = perf_counter()
        codes = bundle.tokens(gen, text, settings, next(seeds), cell.tokens)
        t2 = perf_counter()
        bundle.decode(gen["tokenizer"], codes)
        t3 = perf_counter()
        return stages(t0, t1, t2, t3)
    return run


def stages(t0, t1, t2, t3) -> dict:
    return {"text_ms": (t1 - t0) * 1000, "tokens_ms": (t2 - t1) * 1000, "decode_ms": (t3 - t2) * 1000, "total_ms": (t3 - t0) * 1000}


class TorchModels:
    """The torch modules behind the shipped graphs: the fp32 MiniLM (the shipped text graph is its int8
    quantisation), the generators and their tokenizers' decoders, from the bundle config's checkpoints."""

    def __init__(self, bundle_config: dict, manifest: dict):
        from ..text import minilm

        self.text = minilm.load_encoder()
        tok_ckpt = {t["id"]: t["checkpoint"] for t in bundle_config["tokenizers"]}
        gen_ckpt = {g["id"]: g["checkpoint"] for g in bundle_config["generators"]}
        self.generators = {g["id"]: checkpoints.load_generator(EXPORT_DIR / gen_ckpt[g["id"]])[0] for g in manifest["generators"]}
        self.tokenizers = {g["tokenizer"]: checkpoints.load_tokenizer(EXPORT_DIR / tok_ckpt[g["tokenizer"]])[0]
                           for g in manifest["generators"]}


def torch_request(models: TorchModels, bundle: Bundle, cell: plan.Cell, prompt: str, seeds):
    from ..models.ar.transformer import ARStep, ARTextKV

    gen = bundle.generator(cell.generator)
    tok = bundle.tokenizer(gen["tokenizer"])
    settings = settings_of(bundle.manifest, cell)
    model = models.generators[cell.generator]
    encoding = bundle._text_tokenizer.encode(prompt)
    ids = torch.tensor([encoding.ids], dtype=torch.long)
    mask = torch.tensor([encoding.attention_mask], dtype=torch.long)
    step, text_kv = (ARStep(model), ARTextKV(model)) if cell.kind == "autoregressive" else (None, None)

    def run():
        with torch.no_grad():
            t0 = perf_counter()
            states, _ = models.text(ids, mask)
            states, text_mask = states.numpy(), mask.numpy()
            t1 = perf_counter()
            if cell.kind == "autoregressive":
                step_fn = step_functions.TorchAutoregressiveStep(step, text_kv, states, text_mask, cell.guided)
                codes = sampling.generate_autoregressive(step_fn, special_tokens=gen["special_tokens"], max_tokens=gen["max_tokens"],
                                                         seed=next(seeds), settings=settings, n_tokens=cell.tokens, min_tokens=1)
                codes = np.asarray(codes, np.int64).reshape(1, -1)
            else:
                model_fn = step_functions.TorchMaskedModel(model, states, text_mask, cell.guided)
                codes = sampling.generate_masked(model_fn, n_tokens=cell.tokens, columns=tok["columns"], codebook_size=tok["codebook_size"],
                                                 special_tokens=gen["special_tokens"], seed=next(seeds), settings=settings,
                                                 max_tokens=gen["max_tokens"])[None]
            t2 = perf_counter()
            models.tokenizers[gen["tokenizer"]].decode(torch.as_tensor(codes))
            t3 = perf_counter()
        return stages(t0, t1, t2, t3)
    return run


def summarise(runs: list[dict]) -> dict:
    return {"runs": [{k: round(v, 2) for k, v in r.items()} for r in runs],
            **{f"median_{k}": round(median(r[k] for r in runs), 2) for k in runs[0]}}


def op_profile(path: Path, feeds: dict, work: Path, runs: int = 5) -> dict:
    """Share of node time by operator type (ONNX Runtime's profiler, 1 thread, `runs` runs after a warm-up)."""
    session = ort_session(path, 1, profile=str(work / "profile"))
    for _ in range(runs + 1):
        session.run(None, feeds)
    trace = Path(session.end_profiling())
    per_op: dict[str, float] = defaultdict(float)
    for event in json.loads(trace.read_text()):
        if event.get("cat") == "Node" and event.get("name", "").endswith("_kernel_time"):
            per_op[event["args"]["op_name"]] += event["dur"]
    trace.unlink()
    total = sum(per_op.values()) or 1.0
    return {op: round(us / total, 4) for op, us in sorted(per_op.items(), key=lambda kv: -kv[1])}


def torch_matmul(shape: plan.MatMulShape):
    rng = torch.Generator().manual_seed(1)
    weights = [torch.randn(*((shape.k, shape.n) if i % 2 == 0 else (shape.n, shape.k)), generator=rng) for i in range(shape.depth)]
    x = torch.randn(shape.m, shape.k, generator=rng)

    def run():
        with torch.no_grad():
            h = x
            for w in weights:
                h = h @ w
    return run


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bundle", default=str(MODELS_DIR / "bandai"))
    parser.add_argument("--work", default=str(Path(tempfile.gettempdir()) / "motionscribe-bench"))
    parser.add_argument("--runs", type=int, default=int(os.environ["BENCH_RUNS"]) if os.environ.get("BENCH_RUNS") else None,
                        help="runs per cell for a quick development run (default: BENCH_RUNS, else the config's)")
    parser.add_argument("--run-id", default=os.environ.get("BENCH_RUN"), help="the id the browser phase checks")
    args = parser.parse_args(argv)
    config = json.loads(BUDGETS.read_text())["bench"]
    work = Path(args.work)
    work.mkdir(parents=True, exist_ok=True)
    run_id = args.run_id or datetime.datetime.now(datetime.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    load_before, probe_before = os.getloadavg()[0], speed_probe()
    print(f"native phase {run_id}: CPU speed probe {probe_before:.1f} ms, load {load_before:.2f}", flush=True)

    folder = Path(args.bundle)
    base = Bundle(folder)
    manifest = base.manifest
    prompt = config["prompt"]
    prompt_tokens = len(base._text_tokenizer.encode(prompt).ids)
    request_cells = plan.cells(manifest, config)
    graphs: dict[str, dict] = {}
    cell_rows = []
    for cell in request_cells:
        calls = plan.graph_calls(manifest, cell, prompt_tokens)
        row = {"key": cell.key, "generator": cell.generator, "kind": cell.kind, "seconds": cell.seconds, "tokens": cell.tokens,
               "iterations": cell.iterations, "guidance": cell.guidance, "guided": cell.guided, "graph_calls": {}, "flops": {}}
        for stage, stage_calls in calls.items():
            row["graph_calls"][stage] = []
            for call in stage_calls:
                key = plan.graph_key(call)
                if key not in graphs:
                    counted = flops.count(folder / call["file"], plan.make_feeds(call["feeds"]))
                    graphs[key] = {"graph": call["graph"], "file": call["file"], "feeds": call["feeds"], **counted}
                row["graph_calls"][stage].append({"graph_key": key, "calls": call["calls"]})
            row["flops"][stage] = sum(graphs[c["graph_key"]]["flops"] * c["calls"] for c in row["graph_calls"][stage])
        row["flops"]["total"] = sum(row["flops"].values())
        cell_rows.append(row)
    matmul = [plan.write_matmul_graph(shape, work / f"matmul_{i}.onnx") for i, shape in enumerate(plan.matmul_shapes(manifest))]

    study_config = json.loads(BUDGETS.read_text())["decoder_study"]
    study_all = decoders.export_graphs(study_config, manifest["motion"]["fps"], work)
    study = [d for d in study_all if "file" in d]

    runs = Runs(args.runs or config["runs"], min(config["native_min_runs"], args.runs or config["runs"]), config["native_cell_seconds"])
    bundle_config = json.loads(BUNDLE_CONFIG.read_text())
    torch_models = TorchModels(bundle_config, manifest)
    seeds = iter(range(100, 10**9))
    native = {"onnxruntime": {}, "torch": {}}
    for threads in config["threads"]:
        torch.set_num_threads(threads)
        ort_rows = {"matmul": [], "graphs": {}, "requests": []}
        for mm in matmul:
            session = ort_session(work / mm["file"], threads)
            feeds = plan.make_feeds(mm["feeds"])
            times = runs(timed(lambda: session.run(None, feeds)))
            ort_rows["matmul"].append({"name": mm["name"], "median_ms": round(median(times), 3),
                                       "gflops": round(mm["flops"] / median(times) / 1e6, 2), "runs": len(times)})
        for key, graph in graphs.items():
            ort_rows["graphs"][key] = time_graph(folder / graph["file"], graph["feeds"], threads, runs)
        ort_rows["study_decoders"] = {d["name"]: time_graph(work / d["file"], d["feeds"], threads, runs) for d in study}
        bundle = ThreadedBundle(folder, threads)
        for cell in request_cells:
            ort_rows["requests"].append({"key": cell.key, **summarise(runs(ort_request(bundle, cell, prompt, seeds)))})
        native["onnxruntime"][str(threads)] = ort_rows
        print(f"onnxruntime, {threads} thread(s): done", flush=True)

        torch_rows = {"matmul": [], "requests": [], "study_decoders": {}}
        for d in study:
            times = runs(timed(decoders.torch_decode(d)))
            torch_rows["study_decoders"][d["name"]] = {"median_ms": round(median(times), 3), "runs": len(times)}
        for shape, mm in zip(plan.matmul_shapes(manifest), matmul):
            times = runs(timed(torch_matmul(shape)))
            torch_rows["matmul"].append({"name": mm["name"], "median_ms": round(median(times), 3),
                                         "gflops": round(mm["flops"] / median(times) / 1e6, 2), "runs": len(times)})
        for cell in request_cells:
            torch_rows["requests"].append({"key": cell.key, **summarise(runs(torch_request(torch_models, base, cell, prompt, seeds)))})
        native["torch"][str(threads)] = torch_rows
        print(f"torch, {threads} thread(s): done", flush=True)

    profiles = {key: op_profile(folder / g["file"], plan.make_feeds(g["feeds"]), work) for key, g in graphs.items()}
    probe_after, load_after = speed_probe(), os.getloadavg()[0]
    print(f"native phase {run_id}: CPU speed probe {probe_after:.1f} ms after, load {load_after:.2f}", flush=True)
    result = {
        "run": run_id, "measured_at": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "bundle": manifest["id"], "prompt": prompt, "prompt_tokens": prompt_tokens,
        "host": {"cpus": os.cpu_count(), "cpu": platform.processor() or platform.machine(), "load_1min_before": load_before,
                 "load_1min_after": load_after, "speed_probe_ms_before": probe_before, "speed_probe_ms_after": probe_after,
                 "onnxruntime": ort.__version__, "torch": torch.__version__},
        "runs": {"runs": runs.runs, "min_runs": runs.min_runs, "cell_seconds": runs.cap_s},
        "cells": cell_rows, "graphs": graphs, "matmul": matmul, "decoder_study": study_all, "native": native, "profiles": profiles,
    }
    (work / "native.json").write_text(json.dumps(result, indent=1) + "\n")
    print(f"wrote {work / 'native.json'}")


if __name__ == "__main__":
    main()
