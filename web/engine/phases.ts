// Performance measures (User Timing) around each step of loading a bundle, named `motionscribe:<phase>`: reading a
// file from the cache or the network, hashing it, creating its session, the runtime's start, the tokenizer and the
// understanding file. e2e/visit-phases.spec.ts reads them from the engine worker to show where a visit's time goes.
// A measure costs a few microseconds and nothing is kept but the timeline entry.

export const PHASE_PREFIX = 'motionscribe:';

/** Records `phase` as lasting from `start` (performance.now()) until now; never throws (a runtime without User Timing). */
export function measurePhase(phase: string, start: number, end = performance.now()): void {
  try {
    performance.measure(PHASE_PREFIX + phase, { start, end });
  } catch {
    // No User Timing here: the measure is for benchmarks only.
  }
}

/** Runs `work`, recording how long it took as `phase` (also when it fails). */
export async function timed<T>(phase: string, work: () => Promise<T>): Promise<T> {
  const start = performance.now();
  try {
    return await work();
  } finally {
    measurePhase(phase, start);
  }
}
