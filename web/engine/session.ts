// ONNX Runtime (WASM) sessions: runtime settings, creation from bytes, and I/O name checks against the
// manifest and the contract. The same code runs in the browser worker and in Node (Vitest).
import * as ort from 'onnxruntime-web/wasm';
import type { OnnxFile } from '../contracts/manifest';
import { sha256Hex } from './loader';
import { timed } from './phases';

export { ort };

export interface RuntimeOptions {
  /** Absolute URL of the folder holding ort-wasm-simd-threaded.{wasm,mjs} on our origin; unset in Node. */
  wasmPaths?: string;
  numThreads?: number;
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
 * Sets ORT's global WASM settings. They take effect before the first session only, so a later call with
 * options must agree with the first; a call without options keeps whatever is set (defaults if nothing).
 */
export function configureRuntime(options?: RuntimeOptions): void {
  if (configured && options === undefined) return;
  options ??= {};
  const numThreads = options.numThreads ?? maxThreadCount();
  if (configured) {
    if (ort.env.wasm.numThreads !== numThreads || (options.wasmPaths ?? undefined) !== (ort.env.wasm.wasmPaths ?? undefined)) {
      throw new Error('ONNX Runtime is already configured with other settings');
    }
    return;
  }
  if (options.wasmPaths !== undefined) ort.env.wasm.wasmPaths = options.wasmPaths;
  ort.env.wasm.numThreads = numThreads;
  ort.env.wasm.proxy = false;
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
    session = await timed(`session ${spec.file}`, () => ort.InferenceSession.create(bytes, { executionProviders: ['wasm'], graphOptimizationLevel: 'all' }));
  } catch (err) {
    const message = (err as Error).message ?? String(err);
    // ORT starts its WebAssembly backend on the first session: failing that is the runtime's fault, not the file's.
    if (/no available backend/i.test(message)) {
      throw new ModelLoadError(`The WebAssembly runtime (ONNX Runtime) could not start, so no model can run: ${message}`, spec.file);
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
  return new ort.Tensor('int64', data, dims);
}

export function float32Tensor(values: Float32Array, dims: number[]): ort.Tensor {
  return new ort.Tensor('float32', values, dims);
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
