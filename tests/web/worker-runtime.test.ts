// The worker's runtime choices: how many ORT threads (the page's ?threads= and the default), where the graphs
// run (?ep= and what the browser offers) and how often it reports progress to the page.
import { afterEach, describe, expect, it, vi } from 'vitest';
import { availableExecutionProvider, maxThreadCount } from '../../web/engine/session';
import { requestedExecutionProvider, requestedThreads } from '../../web/app/runtimeChoice';
import { throttleProgress } from '../../web/worker/progress';

describe('thread count', () => {
  afterEach(() => vi.unstubAllGlobals());

  it('reads ?threads= and refuses what is not a whole number in range', () => {
    expect(requestedThreads('?models=bandai')).toBeUndefined();
    expect(requestedThreads('?models=bandai&threads=1')).toBe(1);
    expect(requestedThreads('?threads=3')).toBe(3);
    for (const bad of ['0', '-1', '1.5', 'two', '', '65']) {
      expect(() => requestedThreads(`?threads=${bad}`)).toThrow(`?threads= must be a whole number from 1 to 64, got "${bad}"`);
    }
  });

  it('defaults to every core up to 4 when isolated, and one thread when not', () => {
    vi.stubGlobal('crossOriginIsolated', true);
    for (const [cores, want] of [[1, 1], [2, 2], [4, 4], [8, 4], [16, 4]]) {
      vi.stubGlobal('navigator', { hardwareConcurrency: cores });
      expect(maxThreadCount()).toBe(want);
    }
    vi.stubGlobal('crossOriginIsolated', false);
    vi.stubGlobal('navigator', { hardwareConcurrency: 8 });
    expect(maxThreadCount()).toBe(1);
  });
});

describe('execution provider', () => {
  afterEach(() => vi.unstubAllGlobals());

  it('reads ?ep= and refuses what it does not know', () => {
    expect(requestedExecutionProvider('?models=bandai')).toBeUndefined();
    expect(requestedExecutionProvider('?ep=webgpu')).toBe('webgpu');
    expect(requestedExecutionProvider('?ep=WASM')).toBe('wasm');
    for (const bad of ['gpu', '', 'webgl']) {
      expect(() => requestedExecutionProvider(`?ep=${bad}`)).toThrow(`?ep= must be "wasm" or "webgpu", got "${bad}"`);
    }
  });

  it('gives WebGPU only where the browser has an adapter, else WebAssembly with the reason', async () => {
    expect(await availableExecutionProvider('wasm')).toEqual({ provider: 'wasm' });
    vi.stubGlobal('navigator', { hardwareConcurrency: 2, gpu: { requestAdapter: async () => ({}) } });
    expect(await availableExecutionProvider('webgpu')).toEqual({ provider: 'webgpu' });
    vi.stubGlobal('navigator', { hardwareConcurrency: 2, gpu: { requestAdapter: async () => null } });
    expect(await availableExecutionProvider('webgpu')).toEqual({ provider: 'wasm', note: expect.stringMatching(/no WebGPU adapter/) });
    vi.stubGlobal('navigator', { hardwareConcurrency: 2, gpu: { requestAdapter: async () => { throw new Error('lost'); } } });
    expect((await availableExecutionProvider('webgpu')).provider).toBe('wasm');
    vi.stubGlobal('navigator', { hardwareConcurrency: 2 });
    expect(await availableExecutionProvider('webgpu')).toEqual({ provider: 'wasm', note: expect.stringMatching(/has no WebGPU/) });
  });
});

describe('progress to the page', () => {
  it('keeps the first and last message of each stage and at most one per interval between', () => {
    let clock = 0;
    const sent: string[] = [];
    const progress = throttleProgress((p) => sent.push(`${p.stage} ${p.done}/${p.total}`), 50, () => clock);
    progress({ stage: 'text', done: 0, total: 1 });
    progress({ stage: 'text', done: 1, total: 1 });
    for (let s = 1; s <= 49; s++) {
      clock += 4;                       // 4 ms per step: 196 ms in all
      progress({ stage: 'generate', done: s, total: 49 });
    }
    progress({ stage: 'decode', done: 0, total: 1 });
    expect(sent).toEqual([
      'text 0/1', 'text 1/1',
      'generate 1/49', 'generate 14/49', 'generate 27/49', 'generate 40/49', 'generate 49/49',
      'decode 0/1',
    ]);
  });

  it('reports each file of a load', () => {
    const sent: string[] = [];
    const progress = throttleProgress((p) => sent.push('file' in p ? `${p.file} ${p.done}` : p.stage), 50, () => 0);
    progress({ stage: 'file', file: 'a.onnx', done: 0, total: 1 });
    progress({ stage: 'file', file: 'b.onnx', done: 0, total: 1 });
    progress({ stage: 'file', file: 'b.onnx', done: 1, total: 1 });
    expect(sent).toEqual(['a.onnx 0', 'b.onnx 0', 'b.onnx 1']);
  });
});
