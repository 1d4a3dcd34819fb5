// The app's handle on engine.worker.ts: one promise per request, progress through a callback.
import type { Manifest } from '../contracts/manifest';
import type {
  ChainRequest, GenerateProgress, GenerateRequest, GenerateResult, LoadProgress, ReconstructRequest, ReconstructResult, Understood,
} from '../engine/api';
import type { ExecutionProvider } from '../engine/session';
import type { WorkerError, WorkerRequest, WorkerResponse } from './protocol';

export class EngineError extends Error {
  constructor(readonly detail: WorkerError) {
    super(detail.message);
    this.name = 'EngineError';
  }
}

/** The worker stopped (an uncaught error, a message it could not read, or no reply in time) and was restarted. */
export class EngineCrashError extends EngineError {
  constructor(reason: string, reloading: boolean) {
    super({
      kind: 'runtime',
      message: `the engine stopped (${reason}) and was restarted${reloading ? ', reloading the model bundle' : ''}; try again`,
    });
    this.name = 'EngineCrashError';
  }
}

/** No WebAssembly here (an old browser, or one with it switched off): the models cannot run at all. */
export const NO_WASM_MESSAGE = 'This browser has no WebAssembly (it may be switched off by a security setting), and '
  + 'MotionScribe\'s models run on WebAssembly: use a current Chrome, Edge, Firefox or Safari with WebAssembly enabled';

type Pending = {
  resolve: (value: WorkerResponse) => void;
  reject: (err: Error) => void;
  onProgress?: (p: LoadProgress | GenerateProgress) => void;
  /** Restarted on every message for this request; unset for loads (their files may take long). */
  watchdog?: ReturnType<typeof setTimeout>;
};

export interface LoadOptions {
  /** ONNX Runtime threads wanted (capped by what the page allows); unset, the engine's default. */
  threads?: number;
  /** Where ORT's WASM files are (protocol.ts); unset, the app's own. */
  wasmPaths?: string;
  /** The generator the first request will use, loaded with the bundle; unset, the bundle's first. */
  generator?: string;
  /** 'webgpu' asks for WebGPU; unset, WebAssembly. */
  executionProvider?: ExecutionProvider;
}

export interface Loaded {
  manifest: Manifest;
  threads: number;
  /** Where the graphs run. */
  executionProvider: ExecutionProvider;
  /** Why that is not the provider asked for. */
  note?: string;
}

export interface EngineClientOptions {
  createWorker?: () => Worker;
  /** A generate or reconstruct request with no message (progress or reply) for this long counts as a crash. */
  stallMs?: number;
  /** Called after each motion the worker delivers (the app keeps its shell for offline use after the first). */
  onGenerated?: () => void;
}

const newEngineWorker = () => new Worker(new URL('./engine.worker.ts', import.meta.url), { type: 'module', name: 'motionscribe-engine' });
/**
 * Generation reports progress every step (at most every 50 ms), but a reconstruction of a long upload runs its
 * graphs without any: two minutes of silence is a hung worker, well past either.
 */
const DEFAULT_STALL_MS = 120_000;

export class EngineClient {
  private worker: Worker;
  private readonly pending = new Map<number, Pending>();
  private nextId = 1;
  private readonly createWorker: () => Worker;
  private readonly stallMs: number;
  private readonly onGenerated: () => void;
  /** The last load that succeeded: replayed into a restarted worker, so the next request finds its bundle. */
  private loaded: { manifestUrl: string } & LoadOptions | null = null;
  private reloadId: number | null = null;

  constructor(options: EngineClientOptions = {}) {
    this.createWorker = options.createWorker ?? newEngineWorker;
    this.stallMs = options.stallMs ?? DEFAULT_STALL_MS;
    this.onGenerated = options.onGenerated ?? (() => {});
    this.worker = this.startWorker();
  }

  private startWorker(): Worker {
    const worker = this.createWorker();
    worker.onmessage = (event: MessageEvent<WorkerResponse>) => this.receive(event.data);
    worker.onerror = (event) => this.crashed(event.message || 'an uncaught error in the engine worker');
    worker.onmessageerror = () => this.crashed('a message from the engine worker could not be read');
    return worker;
  }

  /** Rejects everything in flight, replaces the worker and replays the bundle load into the new one. */
  private crashed(reason: string): void {
    // A crash while replaying the load would loop: then the bundle is not reloaded again.
    const replay = this.reloadId === null || !this.pending.has(this.reloadId) ? this.loaded : null;
    if (!replay) this.loaded = null;
    const error = new EngineCrashError(reason, replay !== null);
    for (const p of this.pending.values()) {
      clearTimeout(p.watchdog);
      p.reject(error);
    }
    this.pending.clear();
    this.worker.terminate();
    this.worker = this.startWorker();
    this.reloadId = null;
    if (replay) {
      const id = this.nextId++;
      this.reloadId = id;
      // Requests sent meanwhile queue behind this load in the worker; a failed reload shows on the next request.
      this.send({ type: 'load', id, ...replay }).catch(() => {});
    }
  }

  private arm(p: Pending): void {
    clearTimeout(p.watchdog);
    p.watchdog = setTimeout(() => this.crashed(`no reply for ${Math.round(this.stallMs / 1000)} s`), this.stallMs);
  }

  private receive(msg: WorkerResponse): void {
    // Any message shows the worker alive; requests queued behind a slow one (a replayed load) must not time out.
    for (const armed of this.pending.values()) if (armed.watchdog !== undefined) this.arm(armed);
    const p = this.pending.get(msg.id);
    if (!p) return;
    if (msg.type === 'progress') return p.onProgress?.(msg.progress);
    clearTimeout(p.watchdog);
    this.pending.delete(msg.id);
    if (msg.type === 'error') p.reject(new EngineError(msg.error));
    else p.resolve(msg);
    if (msg.type === 'generated') this.onGenerated();
  }

  private send(request: WorkerRequest, onProgress?: Pending['onProgress']): Promise<WorkerResponse> {
    return new Promise((resolve, reject) => {
      const p: Pending = { resolve, reject, onProgress };
      this.pending.set(request.id, p);
      if (request.type !== 'load') this.arm(p);
      this.worker.postMessage(request);
    });
  }

  async load(manifestUrl: string, onProgress?: (p: LoadProgress) => void, options: LoadOptions = {}): Promise<Loaded> {
    if (typeof WebAssembly !== 'object') throw new EngineError({ kind: 'runtime', message: NO_WASM_MESSAGE });
    const msg = await this.send({ type: 'load', id: this.nextId++, manifestUrl, ...options }, onProgress as Pending['onProgress']);
    if (msg.type !== 'loaded') throw new Error(`Unexpected reply ${msg.type}`);
    this.loaded = { manifestUrl, ...options };
    return { manifest: msg.manifest, threads: msg.threads, executionProvider: msg.executionProvider, ...(msg.note ? { note: msg.note } : {}) };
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

  /** How `text` reads to the loaded bundle; null when it has no understanding file. */
  async understand(text: string): Promise<Understood | null> {
    const msg = await this.send({ type: 'understand', id: this.nextId++, text });
    if (msg.type !== 'understood') throw new Error(`Unexpected reply ${msg.type}`);
    return msg.result;
  }

  /** What the generator reads for `text` with style-menu `style` (its style caption); null when the bundle has no understanding file. */
  async reads(text: string, style: string): Promise<string | null> {
    const msg = await this.send({ type: 'reads', id: this.nextId++, text, style });
    if (msg.type !== 'reading') throw new Error(`Unexpected reply ${msg.type}`);
    return msg.result;
  }

  terminate(): void {
    for (const p of this.pending.values()) clearTimeout(p.watchdog);
    this.worker.terminate();
  }
}
