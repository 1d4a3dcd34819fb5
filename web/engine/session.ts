// ONNX Runtime sessions (WASM, or WebGPU when a page asks): runtime settings, creation from bytes, and I/O name
// checks against the manifest and the contract. The same code runs in the browser worker and in Node (Vitest).
import * as ort from 'onnxruntime-web/wasm';
// In the bundle already: transformers.js (the text tokenizer's library) imports this build statically.
import * as ortWebgpu from 'onnxruntime-web/webgpu';
import type { OnnxFile } from '../contracts/manifest';
import { sha256Hex } from './loader';
import { timed } from './phases';

export { ort };

/**
 * Where the graphs run: 'wasm' (the default, the one the budgets and the Python parity hold for) or 'webgpu', asked
 * for explicitly. WebGPU runs on ORT's WebGPU build, whose own 27 MB WASM (for what stays on the CPU) is fetched only
 * then; its float sums differ from WASM's (logits about 1e-5 apart), so a seed can give another motion there.
 */
export type ExecutionProvider = 'wasm' | 'webgpu';

export interface RuntimeOptions {
  /** Absolute URL of the folder holding ORT's WASM files (ort-wasm-simd-threaded*.{wasm,mjs}) on our origin; unset in Node. */
  wasmPaths?: string;
  numThreads?: number;
  executionProvider?: ExecutionProvider;
}

/** The ORT build sessions and tensors come from: the WASM one, or the WebGPU one when configureRuntime asked for it. */
let runtime: typeof ort = ort;
let provider: ExecutionProvider = 'wasm';
/** The WebGPU EP refuses a session while another is being created: there, creations wait their turn in this chain. */
let creations: Promise<unknown> = Promise.resolve();

function newSession(bytes: Uint8Array): Promise<ort.InferenceSession> {
  // On WebGPU every session warns that its shape ops stay on the CPU, as designed: only errors reach the console there.
  const create = () => runtime.InferenceSession.create(bytes, {
    executionProviders: [provider], graphOptimizationLevel: 'all', ...(provider === 'webgpu' ? { logSeverityLevel: 3 as const } : {}),
  });
  if (provider === 'wasm') return create();
  const session = creations.then(create);
  creations = session.catch(() => {});
  return session;
}

/**
 * The provider a load can have: 'webgpu' only where the browser gives a WebGPU adapter, else 'wasm' with the reason
 * (the page says it; nothing fails).
 */
export async function availableExecutionProvider(wanted: ExecutionProvider): Promise<{ provider: ExecutionProvider; note?: string }> {
  if (wanted === 'wasm') return { provider: 'wasm' };
  const gpu = (globalThis.navigator as { gpu?: { requestAdapter(): Promise<unknown> } } | undefined)?.gpu;
  const adapter = gpu ? await gpu.requestAdapter().catch(() => null) : null;
  if (adapter) return { provider: 'webgpu' };
  return {
    provider: 'wasm',
    note: gpu ? 'WebGPU was asked for, but this browser gave no WebGPU adapter: running on WebAssembly.'
      : 'WebGPU was asked for, but this browser has no WebGPU: running on WebAssembly.',
  };
}

/**
 * Most threads ORT may use here, and the count it gets unless told otherwise: 1 unless cross-origin
 * isolated (SharedArrayBuffer), else the cores, capped at 4. ORT-web's own default is half the cores, but on
 * 2 cores one thread made the 10 guided masked iterations much slower in Chromium and the AR steps no
 * faster (export/results/browser_speed.json: each generator at 1 and 2 threads).
 */
export function maxThreadCount(): number {
  const isolated = (globalThis as { crossOriginIsolated?: boolean }).crossOriginIsolated === true;
  const cores = globalThis.navigator?.hardwareConcurrency ?? 1;
  return isolated ? Math.max(1, Math.min(4, cores)) : 1;
}

let configured = false;

/**
 * Picks the ORT build (the execution provider's) and sets its global WASM settings. They take effect before the first
 * session only, so a later call with options must agree with the first; a call without options keeps whatever is
 * set (defaults if nothing).
 */
export function configureRuntime(options?: RuntimeOptions): void {
  if (configured && options === undefined) return;
  options ??= {};
  const numThreads = options.numThreads ?? maxThreadCount();
  const wanted = options.executionProvider ?? 'wasm';
  if (configured) {
    if (runtime.env.wasm.numThreads !== numThreads || (options.wasmPaths ?? undefined) !== (runtime.env.wasm.wasmPaths ?? undefined)
      || wanted !== provider) {
      throw new Error('ONNX Runtime is already configured with other settings');
    }
    return;
  }
  provider = wanted;
  runtime = wanted === 'webgpu' ? ortWebgpu : ort;
  if (options.wasmPaths !== undefined) runtime.env.wasm.wasmPaths = options.wasmPaths;
  runtime.env.wasm.numThreads = numThreads;
  runtime.env.wasm.proxy = false;
  configured = true;
}

export class ModelLoadError extends Error {
  constructor(message: string, readonly file: string) {
    super(message);
    this.name = 'ModelLoadError';
  }
}

/**
 * Creates a session from a model's bytes, checking the bytes against the manifest's sha256 (unless `checked`: bytes
 * read back from the cache that kept them under that sum once they had matched it) and the session's input/output
 * names against both the manifest entry and the names the contract requires.
 */
export async function createSession(
  bytes: Uint8Array,
  spec: OnnxFile,
  role: string,
  contract: { inputs: readonly string[]; outputs: readonly string[] },
  checked = false,
): Promise<ort.InferenceSession> {
  const digest = checked ? spec.sha256 : await timed(`sha256 ${spec.file}`, () => sha256Hex(bytes));
  if (digest !== spec.sha256) {
    throw new ModelLoadError(
      `${role} "${spec.file}" has sha256 ${digest}, the manifest says ${spec.sha256}: the file is damaged or from another bundle version`,
      spec.file,
    );
  }
  configureRuntime();
  let session: ort.InferenceSession;
  try {
    session = await timed(`session ${spec.file}`, () => newSession(bytes));
  } catch (err) {
    const message = (err as Error).message ?? String(err);
    // ORT starts its WebAssembly backend on the first session: failing that is the runtime's fault, not the file's.
    if (/no available backend/i.test(message)) {
      throw new ModelLoadError(provider === 'webgpu'
        ? `The WebGPU runtime (ONNX Runtime) could not start, so no model can run; without ?ep=webgpu the page runs on WebAssembly: ${message}`
        : `The WebAssembly runtime (ONNX Runtime) could not start, so no model can run: ${message}`, spec.file);
    }
    // On WebGPU a graph the WASM build runs can still fail in its kernels: that is the provider's, not the file's.
    if (provider === 'webgpu') {
      throw new ModelLoadError(`WebGPU could not run ${role} "${spec.file}"; without ?ep=webgpu the page runs on WebAssembly: ${message}`, spec.file);
    }
    // Its bytes matched the manifest, so the manifest itself names a file that is not a usable ONNX graph.
    throw new ModelLoadError(`Could not load ${role} "${spec.file}" as an ONNX model: ${message}`, spec.file);
  }
  const check = (kind: 'input' | 'output', actual: readonly string[], declared: string[], required: readonly string[]) => {
    const missing = [...new Set([...declared, ...required])].filter((name) => !actual.includes(name));
    if (missing.length) {
      throw new ModelLoadError(
        `${role} "${spec.file}" has no ${kind} named ${missing.map((n) => `"${n}"`).join(', ')} (it has ${actual.join(', ')})`,
        spec.file,
      );
    }
  };
  check('input', session.inputNames, spec.inputs.map((t) => t.name), contract.inputs);
  check('output', session.outputNames, spec.outputs.map((t) => t.name), contract.outputs);
  return session;
}

export function int64Tensor(values: ArrayLike<number>, dims: number[]): ort.Tensor {
  const data = new BigInt64Array(values.length);
  for (let i = 0; i < values.length; i++) data[i] = BigInt(values[i]);
  return new runtime.Tensor('int64', data, dims);
}

export function float32Tensor(values: Float32Array, dims: number[]): ort.Tensor {
  return new runtime.Tensor('float32', values, dims);
}

/** An output's data as float32, refusing non-finite values (a broken model must not pass silently). */
export function finiteFloats(tensor: ort.Tensor | undefined, what: string): Float32Array {
  if (!tensor) throw new Error(`${what}: output missing`);
  if (tensor.type !== 'float32') throw new Error(`${what}: expected float32, got ${tensor.type}`);
  const data = tensor.data as Float32Array;
  for (let i = 0; i < data.length; i++) {
    if (!Number.isFinite(data[i])) throw new Error(`${what}: the model produced a non-finite value (${data[i]}) at index ${i}`);
  }
  return data;
}

export function integers(tensor: ort.Tensor | undefined, what: string): Int32Array {
  if (!tensor) throw new Error(`${what}: output missing`);
  const data = tensor.data as BigInt64Array | Int32Array;
  return data instanceof BigInt64Array ? Int32Array.from(data, (v) => Number(v)) : Int32Array.from(data);
}
