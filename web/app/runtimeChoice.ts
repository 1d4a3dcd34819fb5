// What the page URL asks of ONNX Runtime: `?threads=<n>` threads instead of the engine's default (benchmarks compare
// them), `?ep=webgpu` WebGPU instead of WebAssembly (session.ts: ExecutionProvider).
import type { ExecutionProvider } from '../engine/session';

export class RuntimeChoiceError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'RuntimeChoiceError';
  }
}

/** The thread count the page URL asks for, or undefined for the engine's default. */
export function requestedThreads(search: string): number | undefined {
  const value = new URLSearchParams(search).get('threads');
  if (value === null) return undefined;
  const n = Number(value);
  if (!/^\d+$/.test(value.trim()) || n < 1 || n > 64) {
    throw new RuntimeChoiceError(`?threads= must be a whole number from 1 to 64, got "${value}"`);
  }
  return n;
}

/** The execution provider the page URL asks for, or undefined for the engine's default (WebAssembly). */
export function requestedExecutionProvider(search: string): ExecutionProvider | undefined {
  const value = new URLSearchParams(search).get('ep');
  if (value === null) return undefined;
  const wanted = value.trim().toLowerCase();
  if (wanted !== 'wasm' && wanted !== 'webgpu') {
    throw new RuntimeChoiceError(`?ep= must be "wasm" or "webgpu", got "${value}"`);
  }
  return wanted;
}
