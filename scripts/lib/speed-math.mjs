// The arithmetic of the speed table (scripts/browser-speed-table.mjs): rates, shares of the MatMul rate,
// ratios to native, budget scaling by the host's speed probe, and what bounds a missed budget. Pure functions,
// tested by tests/web/speedMath.test.ts.

/** GFLOP/s of `flops` done in `ms` milliseconds. */
export function gflops(flops, ms) {
  if (!(ms > 0)) throw new Error(`a rate needs a positive time, got ${ms} ms`);
  return flops / ms / 1e6;
}

/** a / b, or null when either is missing (a figure without its native counterpart). */
export function ratio(a, b) {
  return a == null || b == null || !(b > 0) ? null : a / b;
}

/** The share of the MatMul rate (GFLOP/s) that `flops` in `ms` reach. */
export function shareOfRate(flops, ms, rateGflops) {
  return gflops(flops, ms) / rateGflops;
}

/**
 * A time budget on this host: the budget holds on a host whose probe reads <= probeBudgetMs; on a slower host it
 * grows by probe / probeBudgetMs (never shrinks on a faster one).
 */
export function scaleBudget(budgetMs, probeMs, probeBudgetMs) {
  return budgetMs * Math.max(1, probeMs / probeBudgetMs);
}

/** Met or not, and by how much: `over` > 0 is the amount past the budget (ms or share points). */
export function verdict(value, budget, { atLeast = false } = {}) {
  const met = atLeast ? value >= budget : value <= budget;
  return { met, over: atLeast ? budget - value : value - budget, relative: atLeast ? value / budget : value / budget };
}

/**
 * The autoregressive loop's cost per step beyond its step graph: (token-generation time - the text graph's run)
 * / steps - the step graph's own run time, all medians in ms.
 */
export function stepOverhead(tokensMs, textGraphMs, steps, stepGraphMs) {
  return (tokensMs - textGraphMs) / steps - stepGraphMs;
}

/**
 * What bounds a request's time: each stage's arithmetic at the MatMul rate (the FLOPs floor), the graphs' time
 * above that floor (memory traffic and the operators that are not MatMul/Conv), and the request's time outside
 * its graph runs (per-call overhead: sampling, tensors, messages). `stages` maps a stage to
 * { ms: the request's time for it, graph_ms: its graph runs timed alone, flops }; `rateGflops` is the MatMul rate.
 */
export function decompose(stages, rateGflops) {
  let flopsMs = 0;
  let traffic = 0;
  let overhead = 0;
  let largest = null;
  for (const [stage, { ms, graph_ms: graphMs, flops }] of Object.entries(stages)) {
    const floor = flops / rateGflops / 1e6;
    flopsMs += Math.min(floor, graphMs);
    traffic += Math.max(0, graphMs - floor);
    overhead += ms - graphMs;
    if (!largest || ms > largest.ms) largest = { stage, ms, flops };
  }
  const parts = { flops_ms: flopsMs, memory_traffic_ms: traffic, overhead_ms: overhead };
  const [name] = Object.entries({ FLOPs: flopsMs, 'memory traffic': traffic, 'per-call overhead': overhead }).sort((a, b) => b[1] - a[1])[0];
  return { ...parts, bound: name, largest };
}

/** Median and the 10th/90th percentiles (linear interpolation) of a list of numbers. */
export function spread(values) {
  if (!values.length) throw new Error('no values');
  const sorted = [...values].sort((a, b) => a - b);
  const q = (p) => {
    const at = (sorted.length - 1) * p;
    const lo = Math.floor(at);
    return sorted[lo] + (sorted[Math.min(lo + 1, sorted.length - 1)] - sorted[lo]) * (at - lo);
  };
  return { median: q(0.5), p10: q(0.1), p90: q(0.9) };
}

/** Operators whose arithmetic the FLOPs count and the MatMul rate cover. */
export const COMPUTE_OPS = ['MatMul', 'MatMulInteger', 'MatMulNBits', 'Gemm', 'Conv', 'ConvTranspose', 'FusedMatMul', 'FusedConv', 'FusedGemm'];

/** The share of a graph's node time (a profile: operator -> share) spent in COMPUTE_OPS. */
export function computeShare(profile) {
  return Object.entries(profile ?? {}).reduce((sum, [op, share]) => sum + (COMPUTE_OPS.includes(op) ? share : 0), 0);
}

/**
 * Roofline: a graph is compute-bound when its arithmetic per weight byte (FLOPs / weight bytes) reaches the host's
 * balance (the MatMul rate over the rate weights stream at, both measured) and its FLOPs take at least minMs at the
 * MatMul rate (smaller graphs are held by per-call overhead whatever their intensity).
 */
export function computeBound(flops, weightBytes, rateGflops, bandwidthGBs, minMs) {
  const balance = rateGflops / bandwidthGBs;
  return flops / weightBytes >= balance && flops / rateGflops / 1e6 >= minMs;
}
