// Messages between the app and engine.worker.ts. Every request carries an id; the worker answers it with
// any number of `progress` messages, then exactly one `loaded`, `generated`, `reconstructed`, `understood`, `reading` or `error`.
import type { Manifest } from '../contracts/manifest';
import type {
  ChainRequest, GenerateProgress, GenerateRequest, GenerateResult, LoadProgress, ReconstructRequest, ReconstructResult, Understood,
} from '../engine/api';
import type { ExecutionProvider } from '../engine/session';

export type WorkerRequest =
  // wasmPaths: absolute URL of the folder holding ORT's WASM files; unset, <base>ort/ on the page's origin
  // (the widget sets it: its worker runs from a blob: URL on someone else's page). generator: the one the first
  // request will use, loaded with the bundle (unset: the bundle's first). executionProvider: 'webgpu' asks for WebGPU
  // (session.ts: ExecutionProvider); unset, WebAssembly.
  | { type: 'load'; id: number; manifestUrl: string; threads?: number; wasmPaths?: string; generator?: string;
      executionProvider?: ExecutionProvider }
  | { type: 'generate'; id: number; request: GenerateRequest }
  /** Answered with `generated`, its result carrying the composition. */
  | { type: 'chain'; id: number; request: ChainRequest }
  | { type: 'reconstruct'; id: number; request: ReconstructRequest }
  /** Answered with `understood`: how the prompt reads to this bundle (null without an understanding file). */
  | { type: 'understand'; id: number; text: string }
  /** Answered with `reading`: the text the generator reads for `text` with style-menu `style` (null without an understanding file). */
  | { type: 'reads'; id: number; text: string; style: string };

/** What went wrong, so the UI can word it: a bad bundle, a missing file, the user's text, their settings, or the runtime. */
export type ErrorKind = 'manifest' | 'file' | 'model' | 'text' | 'request' | 'runtime';

export interface WorkerError { kind: ErrorKind; message: string }

export type WorkerResponse =
  | { type: 'progress'; id: number; progress: LoadProgress | GenerateProgress }
  /** executionProvider: where the graphs run; note: why it is not the one asked for. */
  | { type: 'loaded'; id: number; manifest: Manifest; threads: number; executionProvider: ExecutionProvider; note?: string }
  | { type: 'generated'; id: number; result: GenerateResult }
  | { type: 'reconstructed'; id: number; result: ReconstructResult }
  | { type: 'understood'; id: number; result: Understood | null }
  | { type: 'reading'; id: number; result: string | null }
  | { type: 'error'; id: number; error: WorkerError };
