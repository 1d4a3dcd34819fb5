export function gflops(flops: number, ms: number): number;
export function ratio(a: number | null | undefined, b: number | null | undefined): number | null;
export function shareOfRate(flops: number, ms: number, rateGflops: number): number;
export function scaleBudget(budgetMs: number, probeMs: number, probeBudgetMs: number): number;
export function verdict(value: number, budget: number, options?: { atLeast?: boolean }): { met: boolean; over: number; relative: number };
export function stepOverhead(tokensMs: number, textGraphMs: number, steps: number, stepGraphMs: number): number;
export function decompose(stages: Record<string, { ms: number; graph_ms: number; flops: number }>, rateGflops: number):
  { flops_ms: number; memory_traffic_ms: number; overhead_ms: number; bound: 'FLOPs' | 'memory traffic' | 'per-call overhead'; largest: { stage: string; ms: number; flops: number } | null };
export function spread(values: number[]): { median: number; p10: number; p90: number };
export const COMPUTE_OPS: string[];
export function computeShare(profile: Record<string, number> | undefined): number;
export function computeBound(flops: number, weightBytes: number, rateGflops: number, bandwidthGBs: number, minMs: number): boolean;
