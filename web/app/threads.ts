// `?threads=<n>` asks the engine for n ONNX Runtime threads instead of its default (benchmarks compare them).

export class ThreadChoiceError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'ThreadChoiceError';
  }
}

/** The thread count the page URL asks for, or undefined for the engine's default. */
export function requestedThreads(search: string): number | undefined {
  const value = new URLSearchParams(search).get('threads');
  if (value === null) return undefined;
  const n = Number(value);
  if (!/^\d+$/.test(value.trim()) || n < 1 || n > 64) {
    throw new ThreadChoiceError(`?threads= must be a whole number from 1 to 64, got "${value}"`);
  }
  return n;
}
