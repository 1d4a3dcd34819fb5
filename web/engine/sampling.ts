// The seeded sampler of contracts/README.md ("Sampling"), implemented to the letter so a seed gives the
// same tokens here as in export/motionscribe/sampling.py. Model calls are passed in as callbacks, so this
// module knows nothing about ONNX.

export interface Rng { next(): number }

/** mulberry32 over a uint32 state; `seed` is taken modulo 2^32. */
export function mulberry32(seed: number): Rng {
  if (!Number.isInteger(seed)) throw new Error(`Seed must be an integer, got ${seed}`);
  let s = Number(BigInt.asUintN(32, BigInt(seed)));
  return {
    next() {
      s = (s + 0x6d2b79f5) >>> 0;
      let t = Math.imul(s ^ (s >>> 15), s | 1);
      t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
      return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
    },
  };
}

export interface SamplingOptions {
  temperature: number;
  /** 0 keeps all ids. */
  topK: number;
  /** 1 keeps all ids. */
  topP: number;
  /** Classifier-free guidance scale; 1 means no guidance. */
  guidance: number;
}

type Row = ArrayLike<number>;

/** Step 1: guided logits `u + g (c - u)` in float64 (a copy of `cond` when unguided). */
export function guide(cond: Row, uncond: Row | null, guidance: number): Float64Array {
  const out = Float64Array.from(cond as ArrayLike<number>);
  if (uncond === null || guidance === 1) return out;
  if (uncond.length !== cond.length) throw new Error(`cond/uncond rows differ in length (${cond.length} vs ${uncond.length})`);
  for (let i = 0; i < out.length; i++) out[i] = uncond[i] + guidance * (cond[i] - uncond[i]);
  return out;
}

export function argmax(l: Row): number {
  let best = 0;
  for (let i = 1; i < l.length; i++) if (l[i] > l[best]) best = i;
  return best;
}

/** float64 softmax (max-subtracted). */
export function softmax(l: Row): Float64Array {
  let max = -Infinity;
  for (let i = 0; i < l.length; i++) if (l[i] > max) max = l[i];
  const p = new Float64Array(l.length);
  let sum = 0;
  for (let i = 0; i < l.length; i++) {
    p[i] = l[i] === -Infinity ? 0 : Math.exp(l[i] - max);
    sum += p[i];
  }
  for (let i = 0; i < p.length; i++) p[i] /= sum;
  return p;
}

/** The probability softmax(l) gives id `token`: the same float64 sum and division, without the array. */
export function probabilityOf(l: Row, token: number): number {
  let max = -Infinity;
  for (let i = 0; i < l.length; i++) if (l[i] > max) max = l[i];
  let sum = 0;
  for (let i = 0; i < l.length; i++) sum += l[i] === -Infinity ? 0 : Math.exp(l[i] - max);
  return (l[token] === -Infinity ? 0 : Math.exp(l[token] - max)) / sum;
}

/** Ids sorted by value descending, ties by lower id first. */
function rankDescending(values: Row): number[] {
  const ids = Array.from({ length: values.length }, (_, i) => i);
  return ids.sort((a, b) => (values[b] - values[a]) || (a - b));
}

/**
 * The first k ids of rankDescending(values), found by insertion into a k-long list (the masked sampler draws
 * each of its hundreds of positions from a top-k of 128: sorting every row was most of its time).
 */
export function topIds(values: Row, k: number): Int32Array {
  const ids = new Int32Array(k);
  const kept = new Float64Array(k);
  let n = 0;
  for (let i = 0; i < values.length; i++) {
    const v = values[i];
    // A later id ranks below every earlier id of the same value, hence the strict comparisons.
    if (n === k && !(v > kept[k - 1])) continue;
    let j = n < k ? n++ : k - 1;
    for (; j > 0 && v > kept[j - 1]; j--) {
      kept[j] = kept[j - 1];
      ids[j] = ids[j - 1];
    }
    kept[j] = v;
    ids[j] = i;
  }
  return ids;
}

/**
 * Steps 2-4 on already guided (and, for the caller's bans, already -inf'd) float64 logits `l`.
 * Draws from `rng` exactly once unless temperature is 0. `l` is not modified.
 */
export function sampleGuided(guided: Float64Array, opts: SamplingOptions, rng: Rng): number {
  if (opts.temperature === 0) return argmax(guided);
  const l = new Float64Array(guided.length);
  for (let i = 0; i < l.length; i++) l[i] = guided[i] / opts.temperature;
  if (opts.topK > 0 && opts.topK < l.length) {
    const kept = new Uint8Array(l.length);
    for (const id of topIds(l, opts.topK)) kept[id] = 1;
    for (let i = 0; i < l.length; i++) if (!kept[i]) l[i] = -Infinity;
  }
  if (opts.topP < 1) {
    const p = softmax(l);
    const order = rankDescending(p).filter((id) => l[id] !== -Infinity);
    const kept = new Uint8Array(l.length);
    let cumulative = 0;
    for (const id of order) {
      kept[id] = 1;
      cumulative += p[id];
      if (cumulative >= opts.topP) break;
    }
    for (let i = 0; i < l.length; i++) if (!kept[i]) l[i] = -Infinity;
  }
  const p = softmax(l);
  let total = 0;
  for (let i = 0; i < p.length; i++) total += p[i];
  const threshold = rng.next() * total;
  let running = 0;
  let lastPositive = 0;
  for (let i = 0; i < p.length; i++) {
    running += p[i];
    if (p[i] > 0) lastPositive = i;
    if (running > threshold) return i;
  }
  return lastPositive;
}

/** One full categorical draw (steps 1-4) from a cond row and an optional uncond row. */
export function draw(cond: Row, uncond: Row | null, opts: SamplingOptions, rng: Rng, banned: readonly number[] = []): number {
  const l = guide(cond, uncond, opts.guidance);
  for (const id of banned) l[id] = -Infinity;
  return sampleGuided(l, opts, rng);
}

export interface Logits {
  /** Conditional row(s). */
  cond: Float32Array;
  /** Unconditional row(s) when guided, else null. */
  uncond: Float32Array | null;
}

export interface AutoregressiveSpec {
  end: number;
  begin: number;
  pad: number;
  maxTokens: number;
  /** Number of codes to produce, or null for auto duration (stop at `end`). */
  fixedLength: number | null;
  /** Auto duration: `end` is banned before this many codes (at least 1; minAutoTokens). */
  minTokens?: number;
  /** Codes written at steps 0..k-1 instead of drawn (no PRNG draw); drawing starts at step k. */
  prefix?: readonly number[];
}

/** Feeds `begin`, then each written or drawn code; `step(token, s)` runs the model at step s and returns V logits. */
export async function sampleAutoregressive(
  spec: AutoregressiveSpec,
  opts: SamplingOptions,
  rng: Rng,
  step: (token: number, s: number) => Promise<Logits>,
): Promise<number[]> {
  const limit = spec.fixedLength ?? spec.maxTokens;
  if (limit < 1 || limit > spec.maxTokens) throw new Error(`Token count ${limit} is outside 1..${spec.maxTokens}`);
  const prefix = spec.prefix ?? [];
  if (prefix.length >= limit) throw new Error(`A prefix of ${prefix.length} codes leaves nothing to generate within ${limit} tokens`);
  const floor = spec.fixedLength ?? Math.max(1, Math.min(spec.minTokens ?? 1, spec.maxTokens), prefix.length + 1);
  const codes: number[] = [];
  let token = spec.begin;
  for (let s = 0; codes.length < limit; s++) {
    const { cond, uncond } = await step(token, s);
    if (s < prefix.length) {
      codes.push(prefix[s]);
      token = prefix[s];
      continue;
    }
    const banned = [spec.begin, spec.pad];
    if (s < floor) banned.push(spec.end);
    const id = draw(cond, uncond, opts, rng, banned);
    if (id === spec.end) break;
    codes.push(id);
    token = id;
  }
  return codes;
}

/** The masked generator's auto duration: the length estimator's most likely token count (lowest on ties). */
export function autoLength(lengthLogits: Row, maxTokens: number): number {
  return Math.min(argmax(lengthLogits) + 1, maxTokens);
}

/**
 * The autoregressive generator's auto-duration floor: the smallest n whose estimated probability of a length
 * <= n reaches `quantile` (running sum in ascending order); 1 without a length estimator.
 */
export function minAutoTokens(lengthLogits: Row | null, quantile: number, maxTokens: number): number {
  if (lengthLogits === null || quantile <= 0) return 1;
  const p = softmax(Float64Array.from(lengthLogits as ArrayLike<number>));
  let running = 0;
  for (let i = 0; i < p.length; i++) {
    running += p[i];
    if (running >= quantile) return Math.min(i + 1, maxTokens);
  }
  return Math.min(p.length, maxTokens);
}

export interface MaskedSpec {
  /** Time steps. */
  length: number;
  columns: number;
  codebookSize: number;
  maskId: number;
  steps: number;
  /** Flat [length*columns] tokens kept outside the editable set (inpainting); null = nothing kept. */
  kept: Int32Array | null;
  /** Flat [length*columns] 1 = editable; null = every position. */
  editable: Uint8Array | null;
}

/** The number of positions left masked at step s of S over M editable positions (round half up). */
export function maskedCount(M: number, s: number, S: number): number {
  return Math.floor(M * Math.cos((Math.PI / 2) * (s / S)) + 0.5);
}

/**
 * MoMask-style iterative decoding. `predict(ids)` runs the model on flat [length*columns] ids and
 * returns logits [length*columns*codebookSize] per row.
 */
export async function sampleMasked(
  spec: MaskedSpec,
  opts: SamplingOptions,
  rng: Rng,
  predict: (ids: Int32Array) => Promise<Logits>,
): Promise<Int32Array> {
  const size = spec.length * spec.columns;
  const K = spec.codebookSize;
  if (spec.kept && spec.kept.length !== size) throw new Error(`kept tokens hold ${spec.kept.length} ids, expected ${size}`);
  if (spec.editable && spec.editable.length !== size) throw new Error(`editable mask holds ${spec.editable.length} entries, expected ${size}`);
  if (!spec.kept && spec.editable && spec.editable.some((e) => !e)) throw new Error('Inpainting needs the kept tokens');
  const ids = spec.kept ? Int32Array.from(spec.kept) : new Int32Array(size);
  const score = new Float64Array(size).fill(Infinity);
  const editable: number[] = [];
  for (let i = 0; i < size; i++) {
    if (spec.editable && !spec.editable[i]) continue;
    editable.push(i);
    ids[i] = spec.maskId;
    score[i] = 0;
  }
  const M = editable.length;
  if (M === 0) return ids;
  const S = spec.steps;
  if (!Number.isInteger(S) || S < 1) throw new Error(`steps must be a positive integer, got ${S}`);
  const maskedThisStep = new Uint8Array(size);
  for (let s = 0; s < S; s++) {
    if (s > 0) {
      const n = maskedCount(M, s, S);
      const lowest = [...editable].sort((a, b) => (score[a] - score[b]) || (a - b)).slice(0, n);
      for (const i of lowest) {
        ids[i] = spec.maskId;
        score[i] = 0;
      }
    }
    const { cond, uncond } = await predict(ids);
    for (let i = 0; i < size; i++) {
      if (ids[i] !== spec.maskId) continue;
      const l = guide(cond.subarray(i * K, (i + 1) * K), uncond ? uncond.subarray(i * K, (i + 1) * K) : null, opts.guidance);
      const token = sampleGuided(l, opts, rng);
      ids[i] = token;
      score[i] = probabilityOf(l, token);
      maskedThisStep[i] = 1;
    }
    for (const i of editable) if (!maskedThisStep[i]) score[i] = Infinity;
    maskedThisStep.fill(0);
  }
  return ids;
}
