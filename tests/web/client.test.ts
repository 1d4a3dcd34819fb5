// EngineClient's fault handling (issue #21 item 5) against a fake worker: a crash, an unreadable message or a
// silent worker rejects what is in flight with EngineCrashError, starts a new worker, replays the bundle load
// into it, and the next request works.
import { afterEach, describe, expect, it, vi } from 'vitest';
import type { GenerateRequest } from '../../web/engine/api';
import { EngineClient, EngineCrashError, EngineError, NO_WASM_MESSAGE } from '../../web/worker/client';
import type { WorkerRequest, WorkerResponse } from '../../web/worker/protocol';

class FakeWorker {
  onmessage: ((event: MessageEvent<WorkerResponse>) => void) | null = null;
  onerror: ((event: ErrorEvent) => void) | null = null;
  onmessageerror: ((event: MessageEvent) => void) | null = null;
  readonly received: WorkerRequest[] = [];
  terminated = false;

  postMessage(request: WorkerRequest): void {
    this.received.push(request);
  }
  terminate(): void {
    this.terminated = true;
  }
  reply(message: WorkerResponse): void {
    this.onmessage?.({ data: message } as MessageEvent<WorkerResponse>);
  }
  last(): WorkerRequest {
    return this.received.at(-1)!;
  }
}

const MANIFEST = { id: 'fixtures' } as never;
const REQUEST: GenerateRequest = { text: 'a person waves', seconds: 2, seed: 1 };
const RESULT = { frames: new Float32Array(36), frameCount: 1 } as never;

function client(stallMs?: number) {
  const workers: FakeWorker[] = [];
  const engine = new EngineClient({
    createWorker: () => {
      workers.push(new FakeWorker());
      return workers.at(-1)! as unknown as Worker;
    },
    stallMs,
  });
  return { engine, workers };
}

async function loaded(stallMs?: number) {
  const made = client(stallMs);
  const loading = made.engine.load('http://x/models/fixtures/manifest.json', undefined, { threads: 2 });
  made.workers[0].reply({ type: 'loaded', id: made.workers[0].last().id, manifest: MANIFEST, threads: 2, executionProvider: 'wasm' });
  await loading;
  return made;
}

afterEach(() => {
  vi.useRealTimers();
  vi.unstubAllGlobals();
});

describe('EngineClient restarts a crashed worker', () => {
  it.each([
    ['an uncaught error', (w: FakeWorker) => w.onerror?.({ message: 'RuntimeError: memory access out of bounds' } as ErrorEvent),
      /memory access out of bounds/],
    ['an unreadable message', (w: FakeWorker) => w.onmessageerror?.({} as MessageEvent), /could not be read/],
  ])('on %s: rejects the pending generation, restarts, replays the load, and a retry succeeds', async (_, crash, reason) => {
    const { engine, workers } = await loaded();
    const progress = vi.fn();
    const pending = engine.generate(REQUEST, progress);
    workers[0].reply({ type: 'progress', id: workers[0].last().id, progress: { stage: 'generate', done: 1, total: 8 } });
    expect(progress).toHaveBeenCalledTimes(1);

    crash(workers[0]);
    const error = await pending.catch((err: unknown) => err);
    expect(error).toBeInstanceOf(EngineCrashError);
    expect(error).toBeInstanceOf(EngineError); // the app's describeError words it as a runtime failure
    expect((error as Error).message).toMatch(reason);
    expect((error as Error).message).toMatch(/restarted, reloading the model bundle; try again/);
    expect(workers[0].terminated).toBe(true);
    expect(workers).toHaveLength(2);
    // The new worker got the last successful load first, with the same settings.
    expect(workers[1].received).toEqual([{ type: 'load', id: expect.any(Number), manifestUrl: 'http://x/models/fixtures/manifest.json', threads: 2 }]);

    const retry = engine.generate(REQUEST);
    expect(workers[1].received.map((r) => r.type)).toEqual(['load', 'generate']);
    workers[1].reply({ type: 'loaded', id: workers[1].received[0].id, manifest: MANIFEST, threads: 2, executionProvider: 'wasm' });
    workers[1].reply({ type: 'generated', id: workers[1].last().id, result: RESULT });
    await expect(retry).resolves.toBe(RESULT);
  });

  it('rejects every request in flight, not only the running one', async () => {
    const { engine, workers } = await loaded();
    const first = engine.generate(REQUEST);
    const second = engine.reconstruct({ motion: new Float32Array(36), frameCount: 1, tokenizer: 'conv2d' } as never);
    workers[0].onerror?.({ message: '' } as ErrorEvent);
    await expect(first).rejects.toThrow(/uncaught error in the engine worker/);
    await expect(second).rejects.toBeInstanceOf(EngineCrashError);
  });

  it('counts a worker silent for stallMs as crashed; progress keeps it alive', async () => {
    vi.useFakeTimers();
    const { engine, workers } = await loaded(1000);
    const pending = engine.generate(REQUEST);
    const outcome = pending.catch((err: unknown) => err);
    const id = workers[0].last().id;
    for (let i = 0; i < 5; i++) {
      vi.advanceTimersByTime(900);
      workers[0].reply({ type: 'progress', id, progress: { stage: 'generate', done: i, total: 8 } });
    }
    expect(workers).toHaveLength(1); // 4.5 s of steady progress is not a stall
    vi.advanceTimersByTime(1001);
    const error = await outcome;
    expect(error).toBeInstanceOf(EngineCrashError);
    expect((error as Error).message).toMatch(/no reply for 1 s/);
    expect(workers).toHaveLength(2);
  });

  it('does not time out a finished request, nor a load', async () => {
    vi.useFakeTimers();
    const { engine, workers } = client(1000);
    const loading = engine.load('http://x/m.json');
    vi.advanceTimersByTime(10_000); // loads fetch large files without progress in between
    workers[0].reply({ type: 'loaded', id: workers[0].last().id, manifest: MANIFEST, threads: 1, executionProvider: 'wasm' });
    await loading;
    const pending = engine.generate(REQUEST);
    workers[0].reply({ type: 'generated', id: workers[0].last().id, result: RESULT });
    await expect(pending).resolves.toBe(RESULT);
    vi.advanceTimersByTime(10_000);
    expect(workers).toHaveLength(1);
  });

  it('does not replay a load that crashed the worker itself, so a bundle that kills it cannot loop', async () => {
    const { engine, workers } = client();
    const loading = engine.load('http://x/m.json');
    workers[0].onerror?.({ message: 'out of memory' } as ErrorEvent);
    const error = await loading.catch((err: unknown) => err);
    expect((error as Error).message).toBe('the engine stopped (out of memory) and was restarted; try again');
    expect(workers[1].received).toEqual([]);

    // A crash during the replay of a load that once worked: not replayed a second time either.
    const again = await loaded();
    again.workers[0].onerror?.({ message: 'a' } as ErrorEvent);
    expect(again.workers[1].received.map((r) => r.type)).toEqual(['load']);
    again.workers[1].onerror?.({ message: 'b' } as ErrorEvent);
    expect(again.workers[2].received).toEqual([]);
  });

  it('a worker error reply is an EngineError, with no restart', async () => {
    const { engine, workers } = await loaded();
    const pending = engine.generate(REQUEST);
    workers[0].reply({ type: 'error', id: workers[0].last().id, error: { kind: 'text', message: 'Type a prompt' } });
    await expect(pending).rejects.toThrow('Type a prompt');
    expect(workers).toHaveLength(1);
  });
});

describe('EngineClient without WebAssembly', () => {
  it('refuses to load with a message saying why, before asking the worker', async () => {
    vi.stubGlobal('WebAssembly', undefined);
    const { engine, workers } = client();
    const error = await engine.load('http://x/m.json').catch((err: unknown) => err);
    expect(error).toBeInstanceOf(EngineError);
    expect((error as Error).message).toBe(NO_WASM_MESSAGE);
    expect(workers[0].received).toEqual([]);
  });
});
