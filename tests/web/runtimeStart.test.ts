// The runtime's early start (web/engine/runtimeStart.ts): its one-node graph is a real ONNX model that ORT loads
// and runs, and starting twice starts once.
import { describe, expect, it } from 'vitest';
import { identityModel, startRuntime } from '../../web/engine/runtimeStart';
import { configureRuntime, ort } from '../../web/engine/session';

describe('runtime start', () => {
  it('builds an Identity graph that ORT loads and runs as y = x', async () => {
    configureRuntime();
    const session = await ort.InferenceSession.create(identityModel(), { executionProviders: ['wasm'] });
    expect(session.inputNames).toEqual(['x']);
    expect(session.outputNames).toEqual(['y']);
    const x = new ort.Tensor('float32', Float32Array.from([1.5, -2, 3]), [3]);
    const { y } = await session.run({ x });
    expect(Array.from(y.data as Float32Array)).toEqual([1.5, -2, 3]);
    await session.release();
  });

  it('starts the backend once, however often it is asked', async () => {
    configureRuntime();
    const first = startRuntime();
    expect(startRuntime()).toBe(first);
    await expect(first).resolves.toBeUndefined();
  });
});
