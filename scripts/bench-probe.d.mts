/** The benchmark's CPU speed probe (bench-probe.mjs): ms, lower is faster. */
export function speedProbe(): number;
