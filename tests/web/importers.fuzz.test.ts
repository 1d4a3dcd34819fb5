// Property tests of every browser importer (issue #21 item 3): motion JSON, clip JSON and bare frames
// (web/app/motionFile.ts), OpenPose / ControlNet / ComfyUI keypoint JSON (web/import/keypoints.ts) and zips of them
// (fflate). For any input, malformed, truncated, huge, non-finite, with wrong joint counts or types, an importer
// either returns a motion the app can play (whole frames, every coordinate finite or missing, at least one joint
// there, a sane frame rate) or throws MotionFileError with a short message; never another exception.
//
// Fixed seeds, so a run is reproducible; FUZZ_RUNS sets the runs per property (default 150 here, more in
// scripts/fuzz-importers.mjs), and FUZZ_OUT a folder where the inputs tried per importer are written
// (export/results/fuzzing.json gathers them). Inputs the fuzzing once broke an importer with are replayed from
// tests/fixtures/fuzz_regressions.json.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import fc from 'fast-check';
import { afterAll, describe, expect, it } from 'vitest';
import { makeMotion } from '../../web/app/motion';
import { readDraft, saveDraft, type FormValues } from '../../web/app/settings';
import { MAX_FILE_FRAMES, MAX_FPS, MotionFileError, parseMotionFile, readMotionFiles, type MotionFile } from '../../web/app/motionFile';
import { VALUES_PER_FRAME } from '../../web/contracts/skeleton';
import { PRESETS, frameMotion } from '../../web/export/framing';
import { comfyUiFile, controlNetFiles, openPoseFiles, type NamedFile } from '../../web/export/keypoints';
import { motionDocument } from '../../web/export/motionJson';
import { zipFiles } from '../../web/export/zip';

const RUNS = Number(process.env.FUZZ_RUNS ?? 150);
const SEED = 20261216;
const MAX_MESSAGE = 600;
interface Regression {
  importer: string; name: string; via: 'parseMotionFile' | 'readMotionFiles'; files: { name: string; text?: string; base64?: string }[];
}
const REGRESSIONS: Regression[] =
  JSON.parse(readFileSync(path.resolve(__dirname, '../fixtures/fuzz_regressions.json'), 'utf8')).web;

// ---- valid files of each format, the starting points the mutations break ----

const FPS = 20;
function sampleMotion(frames = 3) {
  const data = new Float32Array(frames * VALUES_PER_FRAME);
  for (let t = 0; t < frames; t++) {
    for (let j = 0; j < 18; j++) {
      data[t * VALUES_PER_FRAME + j * 2] = (j % 5) * 0.05 - 0.1 + t * 0.01;
      data[t * VALUES_PER_FRAME + j * 2 + 1] = -0.9 + j * 0.05;
    }
  }
  return makeMotion(data, FPS, 'down');
}
const MOTION = sampleMotion();
const FRAMED = frameMotion(MOTION, PRESETS['controlnet-512'].framing);
const BASES = {
  motion: motionDocument(MOTION, { caption: 'a person waves', units: 'motion units' }) as unknown,
  clip: { fps: FPS, caption: 'a clip', frames: JSON.parse(JSON.stringify(motionDocument(MOTION).frames)) } as unknown,
  openpose: JSON.parse(openPoseFiles(FRAMED, 'pose')[0].text) as unknown,
  controlnet: JSON.parse(controlNetFiles(FRAMED, 'pose')[0].text) as unknown,
  comfyui: JSON.parse(comfyUiFile(FRAMED, 'pose').text) as unknown,
};

// ---- what breaks them ----

// Numbers JSON cannot hold (NaN, Infinity) and numbers float32 cannot: written into the text as tokens.
const INF = '"__INF__"', NINF = '"__NINF__"', NAN = '"__NAN__"';
const toText = (value: unknown) => JSON.stringify(value)
  .replaceAll(INF, '1e999').replaceAll(NINF, '-1e999').replaceAll(NAN, 'NaN');

const nastyNumber = fc.oneof(
  fc.double(), fc.integer(), fc.constantFrom(0, -0, 1e-320, 1e39, -1e39, 3.5e38, 1e308, -1e308, 2 ** 53 + 1),
  fc.constantFrom('__INF__', '__NINF__', '__NAN__'),
);
const nasty: fc.Arbitrary<unknown> = fc.oneof(
  { weight: 4, arbitrary: nastyNumber },
  fc.constant(null), fc.boolean(), fc.string({ maxLength: 8 }), fc.constant('x'.repeat(5000)),
  fc.array(nastyNumber, { maxLength: 80 }),
  fc.array(fc.array(nastyNumber, { maxLength: 3 }), { maxLength: 20 }),
  fc.dictionary(fc.string({ maxLength: 6 }), nastyNumber, { maxKeys: 3 }),
  fc.jsonValue({ maxDepth: 3 }),
  fc.integer({ min: 1, max: 300 }).map((depth) => JSON.parse('['.repeat(depth) + ']'.repeat(depth))),
);

type Json = unknown;
/** Every path (keys / indices) into a JSON value, the value itself first. */
function paths(value: Json, prefix: (string | number)[] = [], out: (string | number)[][] = []): (string | number)[][] {
  out.push(prefix);
  if (Array.isArray(value)) value.forEach((v, i) => paths(v, [...prefix, i], out));
  else if (typeof value === 'object' && value !== null) Object.entries(value).forEach(([k, v]) => paths(v, [...prefix, k], out));
  return out;
}

type Edit = { at: number; kind: 'replace' | 'delete' | 'duplicate' | 'empty'; value: unknown };
const edit: fc.Arbitrary<Edit> = fc.record({
  at: fc.nat(), kind: fc.constantFrom('replace', 'replace', 'replace', 'delete', 'duplicate', 'empty'), value: nasty,
});

/** The base with a few nodes replaced by nasty values, deleted, duplicated (wrong counts) or emptied. */
function mutate(base: Json, edits: Edit[]): Json {
  const doc = structuredClone(base);
  let root = doc;
  for (const e of edits) {
    const all = paths(root);
    const where = all[e.at % all.length];
    if (where.length === 0) {
      root = e.kind === 'replace' ? e.value : e.kind === 'empty' ? (Array.isArray(root) ? [] : {}) : root;
      continue;
    }
    let parent = root as Record<string | number, unknown>;
    for (const k of where.slice(0, -1)) parent = parent[k] as Record<string | number, unknown>;
    const key = where.at(-1)!;
    if (e.kind === 'replace') parent[key] = e.value;
    else if (e.kind === 'empty') parent[key] = Array.isArray(parent[key]) ? [] : typeof parent[key] === 'object' ? {} : '';
    else if (Array.isArray(parent)) {
      if (e.kind === 'delete') parent.splice(key as number, 1);
      else parent.splice(key as number, 0, structuredClone(parent[key as number]));
    } else if (e.kind === 'delete') delete parent[key];
  }
  return root;
}

const mutated = (base: Json) => fc.array(edit, { minLength: 1, maxLength: 4 }).map((edits) => toText(mutate(base, edits)));
/** Only numbers changed, the structure kept: the inputs an importer most often opens, so its output checks matter. */
const plausible = fc.double({ min: -1e4, max: 1e4, noNaN: true });
const renumbered = (base: Json) => fc.array(fc.record({ at: fc.nat(), value: fc.oneof({ weight: 2, arbitrary: plausible }, nastyNumber) }),
  { minLength: 1, maxLength: 6 })
  .map((edits) => {
    const doc = structuredClone(base);
    const leaves = paths(doc).filter((p) => p.length > 0 && typeof p.reduce<unknown>((n, k) => (n as Record<string | number, unknown>)[k], doc) === 'number');
    for (const e of edits) {
      const where = leaves[e.at % leaves.length];
      let parent = doc as Record<string | number, unknown>;
      for (const k of where.slice(0, -1)) parent = parent[k] as Record<string | number, unknown>;
      parent[where.at(-1)!] = e.value;
    }
    return toText(doc);
  });
const truncated = (base: Json) => fc.nat().map((n) => { const t = toText(base); return t.slice(0, n % t.length); });
/** A format's text in every way it breaks: mutated, cut short, or any JSON at all. */
const brokenText = (base: Json) => fc.oneof(
  { weight: 6, arbitrary: mutated(base) },
  { weight: 4, arbitrary: renumbered(base) },
  { weight: 2, arbitrary: truncated(base) },
  { weight: 1, arbitrary: fc.json({ maxDepth: 4 }) },
  { weight: 1, arbitrary: fc.string({ maxLength: 200 }) },
);

// ---- the property every importer must keep ----

const counts: Record<string, { inputs: number; accepted: number; refused: number }> = {};

/** A motion the player can show: whole frames, finite-or-missing coordinates, one joint at least, a sane rate. */
function checkPlayable(file: MotionFile): void {
  const { motion } = file;
  expect(motion.frameCount).toBeGreaterThanOrEqual(1);
  expect(motion.frameCount).toBeLessThanOrEqual(MAX_FILE_FRAMES);
  expect(motion.frames.length).toBe(motion.frameCount * VALUES_PER_FRAME);
  expect(motion.fps > 0 && motion.fps <= MAX_FPS).toBe(true);
  let present = 0;
  for (let i = 0; i < motion.frames.length; i++) {
    const v = motion.frames[i];
    if (Number.isNaN(v)) continue;
    expect(Number.isFinite(v), `frames[${i}] = ${v}`).toBe(true);
    present += 1;
  }
  expect(present).toBeGreaterThan(0);
}

async function expectTypedOutcome(importer: string, run: () => MotionFile | Promise<MotionFile>): Promise<void> {
  const c = (counts[importer] ??= { inputs: 0, accepted: 0, refused: 0 });
  c.inputs += 1;
  let file: MotionFile;
  try {
    file = await run();
  } catch (err) {
    if (!(err instanceof MotionFileError)) throw err;
    expect(err.message.length).toBeGreaterThan(0);
    expect(err.message.length, err.message.slice(0, 200)).toBeLessThanOrEqual(MAX_MESSAGE);
    c.refused += 1;
    return;
  }
  checkPlayable(file);
  c.accepted += 1;
}

const asFile = (f: { name: string; bytes: Uint8Array | string }) => new File([f.bytes as BlobPart], f.name);
const text = (importer: string, t: string) => expectTypedOutcome(importer, () => parseMotionFile(t, FPS));
const files = (importer: string, fs: { name: string; bytes: Uint8Array | string }[]) =>
  expectTypedOutcome(importer, () => readMotionFiles(fs.map(asFile), FPS));

const params = (offset: number) => ({ seed: SEED + offset, numRuns: RUNS });

afterAll(() => {
  const out = process.env.FUZZ_OUT;
  if (!out) return;
  mkdirSync(out, { recursive: true });
  writeFileSync(path.join(out, 'web.json'), JSON.stringify({ seed: SEED, runs_per_property: RUNS, importers: counts }, null, 1));
});

describe('importers keep their contract on broken input (fast-check)', () => {
  it('MotionScribe motion JSON', async () => {
    await fc.assert(fc.asyncProperty(brokenText(BASES.motion), (t) => text('motion JSON', t)), params(1));
  });

  it('clip JSON and bare frames arrays, with wrong joint counts and types', async () => {
    const frames = (BASES.clip as { frames: unknown[] }).frames;
    const wrongCounts = fc.record({
      frames: fc.nat({ max: 4 }), joints: fc.constantFrom(0, 1, 17, 19, 25, 36), pair: fc.constantFrom(0, 1, 3),
    }).map(({ frames: t, joints, pair }) => JSON.stringify(Array.from({ length: t }, () => Array.from({ length: joints }, () => Array(pair).fill(0.5)))));
    await fc.assert(fc.asyncProperty(
      fc.oneof(brokenText(BASES.clip), brokenText(frames), wrongCounts), (t) => text('clip JSON', t)), params(2));
  });

  it('OpenPose --write_json files, one or several', async () => {
    const several = fc.array(mutated(BASES.openpose), { minLength: 2, maxLength: 5 })
      .map((ts) => ts.map((t, i) => ({ name: `pose_${String(i).padStart(12, '0')}_keypoints.json`, bytes: t })));
    await fc.assert(fc.asyncProperty(fc.oneof(brokenText(BASES.openpose).map((t) => [{ name: 'pose.json', bytes: t }]), several),
      (fs) => files('OpenPose JSON', fs)), params(3));
  });

  it('ControlNet / openpose-editor JSON files, one or several', async () => {
    const several = fc.array(mutated(BASES.controlnet), { minLength: 2, maxLength: 5 })
      .map((ts) => ts.map((t, i) => ({ name: `pose_${i}.json`, bytes: t })));
    await fc.assert(fc.asyncProperty(fc.oneof(brokenText(BASES.controlnet).map((t) => [{ name: 'pose.json', bytes: t }]), several),
      (fs) => files('ControlNet JSON', fs)), params(4));
  });

  it('ComfyUI POSE_KEYPOINT lists', async () => {
    await fc.assert(fc.asyncProperty(brokenText(BASES.comfyui), (t) => text('ComfyUI JSON', t)), params(5));
  });

  it('zips: damaged bytes, truncated, and well-formed zips of broken files', async () => {
    const good = zipFiles(controlNetFiles(FRAMED, 'pose'));
    const damagedBytes = fc.array(fc.record({ at: fc.nat(), value: fc.integer({ min: 0, max: 255 }) }), { minLength: 1, maxLength: 8 })
      .map((flips) => {
        const bytes = good.slice();
        for (const f of flips) bytes[f.at % bytes.length] = f.value;
        return bytes;
      });
    const cut = fc.nat().map((n) => good.slice(0, n % good.length));
    const ofBroken = fc.array(fc.record({ name: fc.constantFrom('a.json', 'b.JSON', 'dir/c.json', '__MACOSX/d.json', 'e.txt'), body: mutated(BASES.openpose) }),
      { minLength: 0, maxLength: 4 })
      .map((entries) => zipFiles(entries.map((e, i) => ({ name: `${i}_${e.name}`, text: e.body }) satisfies NamedFile)));
    const randomBytes = fc.uint8Array({ maxLength: 400 });
    await fc.assert(fc.asyncProperty(fc.oneof(damagedBytes, cut, ofBroken, randomBytes),
      (bytes) => files('zip', [{ name: 'poses.zip', bytes }])), params(6));
  });

  it('huge inputs: too many frames, files or bytes are refused with a message', async () => {
    // Few runs: each input is large. Frame counts just over the limit, in each format.
    const overLimit = fc.constantFrom('clip', 'frames', 'motion', 'comfyui').map((kind) => {
      const n = MAX_FILE_FRAMES + 1;
      const joints = Array.from({ length: 18 }, () => [0.1, 0.2]);
      if (kind === 'clip') return JSON.stringify({ fps: 20, frames: Array(n).fill(joints) });
      if (kind === 'frames') return JSON.stringify(Array(n).fill(joints));
      if (kind === 'motion') return JSON.stringify({ ...(BASES.motion as object), frames: Array(n).fill(joints) });
      return JSON.stringify(Array(n).fill((BASES.comfyui as unknown[])[0]));
    });
    await fc.assert(fc.asyncProperty(overLimit, (t) => text('huge inputs', t)), { seed: SEED + 7, numRuns: Math.min(RUNS, 8) });
    // Nesting far deeper than any recursive printer or validator survives, where each format expects a value.
    const deep = (n: number) => '['.repeat(n) + ']'.repeat(n);
    const nests = fc.record({ depth: fc.integer({ min: 1000, max: 200_000 }), where: fc.constantFrom(
      (d: string) => d,
      (d: string) => `{"fps":20,"frames":[[${d}]]}`,
      (d: string) => `[[${d}]]`,
      (d: string) => toText(BASES.motion).replace('[-0.100000001', `[${d}`),
      (d: string) => `{"version":1.3,"people":[{"pose_keypoints_2d":${d}}]}`,
      (d: string) => `[{"canvas_width":512,"canvas_height":512,"people":[${d}]}]`,
    ) });
    await fc.assert(fc.asyncProperty(nests, ({ depth, where }) => text('huge inputs', where(deep(depth)))),
      { seed: SEED + 8, numRuns: Math.min(RUNS, 12) });
    await files('huge inputs', [{ name: 'big.json', bytes: new Uint8Array(33 * 1024 * 1024) }]);
  });

  it('BVH files (web/import/bvh.ts, opened as the app opens them)', async () => {
    const golden: { cases: { bvh: string }[] } = JSON.parse(readFileSync(path.resolve(__dirname, '../fixtures/golden/bvh_import.json'), 'utf8'));
    const bases = golden.cases.map((c) => c.bvh);
    const NASTY = ['nan', 'NaN', 'inf', '-Infinity', '1e999', '1e308', '-1e300', '1e39', '9'.repeat(400), 'abc', '', '{', '}', 'ROOT',
      'JOINT', 'End', 'Site', 'OFFSET', 'CHANNELS', 'MOTION', 'Frames:', 'Frame Time:', '0', '-1', '1e-320', '0.0000001', '99999999', 'Xrotation'];
    const tokenEdit = fc.record({ at: fc.nat(), how: fc.constantFrom('swap', 'swap', 'number', 'delete', 'repeat'),
      value: fc.oneof(fc.constantFrom(...NASTY), fc.string({ maxLength: 6 }), plausible.map(String)) });
    const brokenBvh = fc.oneof(
      { weight: 5, arbitrary: fc.record({ base: fc.constantFrom(...bases), edits: fc.array(tokenEdit, { minLength: 1, maxLength: 5 }) }).map(({ base, edits }) => {
        const tokens = base.split(/(\s+)/);
        const words = tokens.map((t, i) => (/\S/.test(t) ? i : -1)).filter((i) => i >= 0);
        const numbers = words.filter((i) => /^-?[0-9.]+(e-?[0-9]+)?$/i.test(tokens[i]));
        for (const e of edits) {
          const i = (e.how === 'number' ? numbers : words)[e.at % (e.how === 'number' ? numbers : words).length];
          if (e.how === 'delete') tokens[i] = '';
          else if (e.how === 'repeat') tokens[i] = `${tokens[i]} ${tokens[i]}`;
          else tokens[i] = e.value;
        }
        return tokens.join('');
      }) },
      { weight: 2, arbitrary: fc.record({ base: fc.constantFrom(...bases), at: fc.nat() }).map(({ base, at }) => base.slice(0, at % base.length)) },
      { weight: 1, arbitrary: fc.string({ maxLength: 300 }) },
    );
    await fc.assert(fc.asyncProperty(brokenBvh, (t) => files('BVH', [{ name: 'clip.bvh', bytes: t }])), params(9));
  });

  it('the form kept in sessionStorage across a reload (web/app/settings.ts readDraft)', () => {
    const FORM: FormValues = { text: 'a person waves', generator: 'ar_conv2d', duration: 'seconds', seconds: 3, seed: 7,
      temperature: 1, topK: 0, topP: 0.95, guidance: 3, steps: 10, style: 'tired' };
    const storage = (item: string | null) => ({ getItem: () => item, setItem: () => {} }) as unknown as Storage;
    fc.assert(fc.property(fc.oneof(brokenText(FORM), fc.constant(null)), (kept) => {
      const c = (counts['kept form'] ??= { inputs: 0, accepted: 0, refused: 0 });
      c.inputs += 1;
      const draft = readDraft(storage(kept)); // never throws: a draft another version wrote is simply not used
      if (draft === null) return void (c.refused += 1);
      expect(typeof draft.text).toBe('string');
      expect(draft.generator).not.toBe('');
      expect(['auto', 'seconds']).toContain(draft.duration);
      for (const k of ['seconds', 'seed', 'temperature', 'topK', 'topP', 'guidance', 'steps'] as const) expect(typeof draft[k]).toBe('number');
      c.accepted += 1;
    }), params(10));
    let saved = '';
    saveDraft(FORM, { setItem: (_: string, v: string) => { saved = v; } } as unknown as Storage);
    expect(readDraft(storage(saved))).toEqual(FORM);
  });

  it.each(REGRESSIONS.map((r) => [r.importer, r.name, r] as const))('regression (%s): %s', async (importer, _, r) => {
    const fs = r.files.map((f) => ({ name: f.name, bytes: f.base64 !== undefined ? Buffer.from(f.base64, 'base64') : f.text! }));
    if (r.via === 'parseMotionFile') await text(`${importer} (regressions)`, fs[0].bytes as string);
    else await files(`${importer} (regressions)`, fs);
  });
});
