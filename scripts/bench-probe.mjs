// The CPU speed probe of the speed benchmark (npm run bench:browser): a fixed arithmetic loop, median of 5
// timings in ms (lower is faster). The same function runs in the page (e2e/bench-generation.spec.ts passes it
// to page.evaluate, so it must stay self-contained) and here in Node (V8 both), so the native phase
// (motionscribe.bench.native runs `node scripts/bench-probe.mjs`) and the browser phase read the host alike.
export function speedProbe() {
  const a = new Float32Array(1 << 16).map((_, i) => (i % 7) * 0.1);
  const times = [];
  let sink = 0;
  for (let r = 0; r < 5; r++) {
    const t = performance.now();
    for (let k = 0; k < 300; k++) for (let i = 0; i < a.length; i++) sink += a[i] * a[(i + k) & 0xffff];
    times.push(performance.now() - t);
  }
  if (!Number.isFinite(sink)) throw new Error('speed probe overflowed');
  return times.sort((x, y) => x - y)[2];
}

if (import.meta.url === `file://${process.argv[1]}`) console.log(speedProbe().toFixed(2));
