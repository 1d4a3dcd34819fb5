// The speed table's arithmetic (scripts/lib/speed-math.mjs): rates, ratios, budget scaling, what bounds a request.
import { describe, expect, it } from 'vitest';
import {
  computeBound, computeShare, decompose, gflops, ratio, scaleBudget, shareOfRate, spread, stepOverhead, verdict,
} from '../../scripts/lib/speed-math.mjs';

describe('speed table math', () => {
  it('turns FLOPs and milliseconds into GFLOP/s and a share of the MatMul rate', () => {
    expect(gflops(3e9, 100)).toBeCloseTo(30);
    expect(shareOfRate(3e9, 100, 40)).toBeCloseTo(0.75);
    expect(() => gflops(1e9, 0)).toThrow(/positive time/);
  });

  it('gives a ratio only where both figures exist', () => {
    expect(ratio(600, 100)).toBe(6);
    expect(ratio(600, null)).toBeNull();
    expect(ratio(undefined, 100)).toBeNull();
    expect(ratio(600, 0)).toBeNull();
  });

  it('scales a time budget by probe / budget probe on a slower host, never down on a faster one', () => {
    expect(scaleBudget(150, 70, 35)).toBe(300);
    expect(scaleBudget(150, 35, 35)).toBe(150);
    expect(scaleBudget(150, 20, 35)).toBe(150);
  });

  it('says met or not and by how much, for ceilings and for floors', () => {
    expect(verdict(180, 150)).toEqual({ met: false, over: 30, relative: 1.2 });
    expect(verdict(120, 150).met).toBe(true);
    const share = verdict(0.49, 0.7, { atLeast: true });
    expect(share.met).toBe(false);
    expect(share.over).toBeCloseTo(0.21);
    expect(verdict(0.8, 0.7, { atLeast: true }).met).toBe(true);
  });

  it('takes the step graph and the text graph out of the AR loop time', () => {
    // 49 steps in 100 ms after a 2 ms text graph: 2 ms a step, 1.5 of them the step graph
    expect(stepOverhead(100, 2, 49, 1.5)).toBeCloseTo(0.5);
  });

  it('names the largest of FLOPs floor, time above it, and time outside the graphs', () => {
    const rate = 30;   // GFLOP/s: 3 GFLOP is a 100 ms floor
    const flopsBound = decompose({ decode: { ms: 130, graph_ms: 120, flops: 3e9 }, text: { ms: 10, graph_ms: 9, flops: 0.15e9 } }, rate);
    expect(flopsBound.bound).toBe('FLOPs');
    expect(flopsBound.flops_ms).toBeCloseTo(105);
    expect(flopsBound.memory_traffic_ms).toBeCloseTo(24);
    expect(flopsBound.overhead_ms).toBeCloseTo(11);
    expect(flopsBound.largest).toEqual({ stage: 'decode', ms: 130, flops: 3e9 });
    expect(decompose({ tokens: { ms: 400, graph_ms: 100, flops: 0.3e9 } }, rate).bound).toBe('per-call overhead');
    expect(decompose({ tokens: { ms: 400, graph_ms: 390, flops: 0.3e9 } }, rate).bound).toBe('memory traffic');
    // a graph faster than its floor at the measured rate counts its whole time as FLOPs, none as traffic
    const fast = decompose({ tokens: { ms: 50, graph_ms: 40, flops: 1.5e9 } }, rate);
    expect([fast.flops_ms, fast.memory_traffic_ms]).toEqual([40, 0]);
  });

  it('calls a graph compute-bound above the host balance and past per-call size only', () => {
    // rate 30 GFLOP/s, weights stream at 15 GB/s: balance 2 FLOP per byte
    expect(computeBound(3e9, 1e6, 30, 15, 1)).toBe(true);          // 3000 FLOP/B, 100 ms of arithmetic
    expect(computeBound(9e6, 9e6, 30, 15, 1)).toBe(false);         // 1 FLOP/B: the AR step streams its weights
    expect(computeBound(12e6, 1.5e6, 30, 15, 1)).toBe(false);      // 8 FLOP/B but 0.4 ms: overhead-sized
    expect(computeBound(60e6, 30e6, 30, 15, 1)).toBe(true);        // exactly at the balance, 2 ms
  });

  it('adds up the compute operators of a profile', () => {
    expect(computeShare({ MatMul: 0.5, Conv: 0.2, Add: 0.3 })).toBeCloseTo(0.7);
    expect(computeShare(undefined)).toBe(0);
  });

  it('gives the median and the 10th/90th percentiles', () => {
    expect(spread([5, 1, 3])).toEqual({ median: 3, p10: 1.4, p90: 4.6 });
    expect(spread([1, 2, 3, 4]).median).toBe(2.5);
    expect(() => spread([])).toThrow(/no values/);
  });
});
