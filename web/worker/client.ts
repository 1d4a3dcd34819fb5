// The app's handle on engine.worker.ts: one promise per request, progress through a callback.
import type { Manifest } from '../contracts/manifest';
import type {
  ChainRequest, GenerateProgress, GenerateRequest, GenerateResult, LoadProgress, ReconstructRequest, ReconstructResult,
} from '../engine/api';
import type { WorkerError, WorkerRequest, WorkerResponse } from './protocol';

export class EngineError extends Error {
  constructor(readonly detail: WorkerError) {
    super(detail.message);
    this.name = 'EngineError';
  }
}

type Pending = {
  resolve: (value: WorkerResponse) => void;
  reject: (err: Error) => void;
  onProgress?: (p: LoadProgress | GenerateProgress) => void;
};

export class EngineClient {
  private readonly worker: Worker;
  private readonly pending = new Map<number, Pending>();
  private nextId = 1;

  constructor() {
    this.worker = new Worker(new URL('./engine.worker.ts', import.meta.url), { type: 'module', name: 'motionscribe-engine' });
    this.worker.onmessage = (event: MessageEvent<WorkerResponse>) => this.receive(event.data);
    this.worker.onerror = (event) => {
      const error = new EngineError({ kind: 'runtime', message: `The engine worker failed: ${event.message || 'unknown error'}` });
      for (const p of this.pending.values()) p.reject(error);
      this.pending.clear();
    };
  }

  private receive(msg: WorkerResponse): void {
    const p = this.pending.get(msg.id);
    if (!p) return;
    if (msg.type === 'progress') return p.onProgress?.(msg.progress);
    this.pending.delete(msg.id);
    if (msg.type === 'error') p.reject(new EngineError(msg.error));
    else p.resolve(msg);
  }

  private send(request: WorkerRequest, onProgress?: Pending['onProgress']): Promise<WorkerResponse> {
    return new Promise((resolve, reject) => {
      this.pending.set(request.id, { resolve, reject, onProgress });
      this.worker.postMessage(request);
    });
  }

  /** `threads`: ONNX Runtime threads wanted (capped by what the page allows); unset, the engine's default. */
  async load(manifestUrl: string, onProgress?: (p: LoadProgress) => void, threads?: number): Promise<{ manifest: Manifest; threads: number }> {
    const msg = await this.send({ type: 'load', id: this.nextId++, manifestUrl, threads }, onProgress as Pending['onProgress']);
    if (msg.type !== 'loaded') throw new Error(`Unexpected reply ${msg.type}`);
    return { manifest: msg.manifest, threads: msg.threads };
  }

  async generate(request: GenerateRequest, onProgress?: (p: GenerateProgress) => void): Promise<GenerateResult> {
    const msg = await this.send({ type: 'generate', id: this.nextId++, request }, onProgress as Pending['onProgress']);
    if (msg.type !== 'generated') throw new Error(`Unexpected reply ${msg.type}`);
    return msg.result;
  }

  /** Chained and composed generation (masked generators); the result carries its composition. */
  async chain(request: ChainRequest, onProgress?: (p: GenerateProgress) => void): Promise<GenerateResult> {
    const msg = await this.send({ type: 'chain', id: this.nextId++, request }, onProgress as Pending['onProgress']);
    if (msg.type !== 'generated') throw new Error(`Unexpected reply ${msg.type}`);
    return msg.result;
  }

  async reconstruct(request: ReconstructRequest): Promise<ReconstructResult> {
    const msg = await this.send({ type: 'reconstruct', id: this.nextId++, request });
    if (msg.type !== 'reconstructed') throw new Error(`Unexpected reply ${msg.type}`);
    return msg.result;
  }

  terminate(): void {
    this.worker.terminate();
  }
}
