// BVH text to its skeleton and channel values (export/motionscribe/data/bvh.py's reader, with its limits).
// Every problem is a BvhError with a message naming it; web/import/bvh.ts converts the result to motion units.

export class BvhError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'BvhError';
  }
}

export interface BvhSkeleton {
  names: string[];
  parents: number[];
  offsets: [number, number, number][];
  channels: string[][];
  endSite: boolean[];
}

export interface Bvh {
  skeleton: BvhSkeleton;
  /** Flat [frameCount, channelCount] channel values in file order. */
  values: Float64Array;
  frameCount: number;
  channelCount: number;
  frameTime: number;
}

export const AXES: Record<string, number> = { X: 0, Y: 1, Z: 2 };
/** Source frames read at most (about 28 minutes at 120 fps): the importer holds a few numbers per frame and joint. */
export const MAX_SOURCE_FRAMES = 200_000;
/** The Python reader's limits (export/motionscribe/data/bvh.py, held equal by tests/web/bvh.test.ts): numbers
 * beyond ±1e9 overflow forward kinematics, and a frame time outside 0.1 ms to 60 s is no capture. */
export const MAX_MAGNITUDE = 1e9;
export const MIN_FRAME_TIME = 1e-4;
export const MAX_FRAME_TIME = 60;
const NUMBER = /^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$/;

function number(token: string | undefined, what: string): number {
  if (token === undefined) throw new BvhError(`HIERARCHY ends early (in ${what})`);
  if (!NUMBER.test(token)) throw new BvhError(`${what}: ${JSON.stringify(token.slice(0, 40))} is not a number`);
  const v = Number(token);
  if (!(Math.abs(v) <= MAX_MAGNITUDE)) throw new BvhError(`${what}: ${token.slice(0, 40)} is beyond ±${MAX_MAGNITUDE.toExponential()}`);
  return v;
}

/** Parses BVH text (ROOT/JOINT/End Site, Euler channels in any order, position channels where given). */
export function parseBvh(text: string): Bvh {
  if (typeof text !== 'string') throw new BvhError('A BVH file is text');
  const at = text.indexOf('MOTION');
  if (at < 0) throw new BvhError('No MOTION section');
  const toks = text.slice(0, at).split(/\s+/).filter((t) => t.length > 0);
  if (toks[0] !== 'HIERARCHY') throw new BvhError('The file does not start with HIERARCHY');
  const sk: BvhSkeleton = { names: [], parents: [], offsets: [], channels: [], endSite: [] };
  const stack: number[] = [];
  let pending: number | null = null;
  let i = 1;
  while (i < toks.length) {
    const t = toks[i];
    if (t === 'ROOT' || t === 'JOINT' || (t === 'End' && toks[i + 1] === 'Site')) {
      const isEnd = t === 'End';
      let name: string;
      if (isEnd) {
        if (stack.length === 0) throw new BvhError('End Site outside a joint');
        name = `${sk.names[stack[stack.length - 1]]}_End`;
      } else {
        if (toks[i + 1] === undefined) throw new BvhError(`HIERARCHY ends early (after ${t})`);
        name = toks[i + 1];
        if (t === 'JOINT' && stack.length === 0) throw new BvhError(`JOINT ${name} outside a ROOT`);
      }
      if (pending !== null) throw new BvhError(`${sk.names[pending]} has no '{'`);
      i += 2;
      sk.names.push(name);
      sk.parents.push(stack.length ? stack[stack.length - 1] : -1);
      sk.offsets.push([0, 0, 0]);
      sk.channels.push([]);
      sk.endSite.push(isEnd);
      pending = sk.names.length - 1;
    } else if (t === '{') {
      if (pending === null) throw new BvhError("Unexpected '{' in HIERARCHY");
      stack.push(pending);
      pending = null;
      i += 1;
    } else if (t === '}') {
      if (stack.length === 0) throw new BvhError("Unbalanced '}' in HIERARCHY");
      stack.pop();
      i += 1;
    } else if (t === 'OFFSET' || t === 'CHANNELS') {
      if (stack.length === 0) throw new BvhError(`${t} outside a joint`);
      const j = stack[stack.length - 1];
      if (t === 'OFFSET') {
        sk.offsets[j] = [0, 1, 2].map((k) => number(toks[i + 1 + k], `OFFSET of ${sk.names[j]}`)) as [number, number, number];
        i += 4;
      } else {
        const n = toks[i + 1];
        if (n === undefined || !/^\d$/.test(n)) throw new BvhError(`CHANNELS of ${sk.names[j]}: expected a channel count 0-9, got ${JSON.stringify((n ?? '').slice(0, 20))}`);
        const chans = toks.slice(i + 2, i + 2 + Number(n));
        if (chans.length < Number(n)) throw new BvhError(`HIERARCHY ends early (in CHANNELS of ${sk.names[j]})`);
        for (const c of chans) {
          if (c.length !== 9 || !(c[0] in AXES) || (c.slice(1) !== 'position' && c.slice(1) !== 'rotation')) {
            throw new BvhError(`Unknown channel ${JSON.stringify(c.slice(0, 20))} on ${sk.names[j]}`);
          }
        }
        sk.channels[j] = chans;
        i += 2 + Number(n);
      }
    } else {
      throw new BvhError(`Unexpected token ${JSON.stringify(t.slice(0, 40))} in HIERARCHY`);
    }
  }
  if (stack.length > 0 || pending !== null) throw new BvhError("Unclosed '{' in HIERARCHY");
  if (sk.names.length === 0) throw new BvhError('HIERARCHY has no joints');

  const motionText = text.slice(at + 'MOTION'.length);
  const m = /Frames:\s*(\d+)\s*Frame Time:\s*([-+0-9.eE]+)/.exec(motionText);
  if (!m) throw new BvhError("MOTION lacks 'Frames:' / 'Frame Time:'");
  const frameCount = Number(m[1]);
  const frameTime = number(m[2], 'Frame Time');
  if (!(frameTime >= MIN_FRAME_TIME && frameTime <= MAX_FRAME_TIME)) {
    throw new BvhError(`Bad Frame Time ${m[2].slice(0, 20)}: seconds per frame must be ${MIN_FRAME_TIME} to ${MAX_FRAME_TIME}`);
  }
  if (frameCount < 1) throw new BvhError('MOTION has no frames');
  if (frameCount > MAX_SOURCE_FRAMES) throw new BvhError(`MOTION has ${m[1].slice(0, 12)} frames; at most ${MAX_SOURCE_FRAMES} are read`);
  const channelCount = sk.channels.reduce((s, c) => s + c.length, 0);
  const need = frameCount * channelCount;
  const values = new Float64Array(need);
  const word = /\S+/g;
  word.lastIndex = m.index + m[0].length;
  for (let k = 0; k < need; k++) {
    const w = word.exec(motionText);
    if (!w) throw new BvhError(`MOTION has ${k} values, expected ${frameCount} frames x ${channelCount} channels`);
    values[k] = number(w[0], `MOTION frame ${Math.floor(k / channelCount)}`);
  }
  return { skeleton: sk, values, frameCount, channelCount, frameTime };
}
