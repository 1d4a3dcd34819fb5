// Rig maps (contracts/rigs/*.json, schema contracts/rig-map.schema.json): which joint of a BVH skeleton plays
// each COCO-18 joint. The same files and the same choice rule as export/motionscribe/data/rigmap.py.
import Ajv from 'ajv';
import schema from '../../contracts/rig-map.schema.json';

export const REQUIRED_KEYS = [
  'neck', 'right_shoulder', 'right_elbow', 'right_wrist', 'left_shoulder', 'left_elbow', 'left_wrist',
  'right_hip', 'right_knee', 'right_ankle', 'left_hip', 'left_knee', 'left_ankle', 'head',
] as const;
export const FACE_KEYS = ['nose', 'right_eye', 'left_eye', 'right_ear', 'left_ear'] as const;
const OPTIONAL_KEYS: readonly string[] = [...FACE_KEYS, 'right_toe', 'left_toe'];

export type Up = '+x' | '-x' | '+y' | '-y' | '+z' | '-z';

export interface RigMap {
  name: string;
  joints: Record<string, string | number>;
  up: Up;
  faceOffsets?: Record<string, [number, number, number]>;
}

export class RigMapError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'RigMapError';
  }
}

interface RigMapFile {
  name?: string;
  up?: Up;
  joints: Record<string, string | number>;
  face_offsets?: Record<string, [number, number, number]>;
}

const validate = new Ajv({ allErrors: true, strict: true }).compile<RigMapFile>(schema);

/** A rig map from its JSON (a contracts/rigs file, or one a user wrote); RigMapError naming the first problem. */
export function rigMapFromJson(json: unknown, fallbackName: string): RigMap {
  if (!validate(json)) {
    const e = validate.errors?.[0];
    throw new RigMapError(`Rig map ${fallbackName}: ${e ? `${e.instancePath || 'the file'} ${e.message}` : 'invalid'}`);
  }
  return { name: json.name ?? fallbackName, joints: json.joints, up: json.up ?? '+y', faceOffsets: json.face_offsets };
}

const files = import.meta.glob('../../contracts/rigs/*.json', { eager: true, import: 'default' });

/** The built-in maps in file-name order, without index-based maps (SMPL-22), which would match any skeleton
 * with enough joints (as builtin_rig_maps in Python). */
export const BUILTIN_RIG_MAPS: readonly RigMap[] = Object.keys(files).sort()
  .map((path) => rigMapFromJson(files[path], path.replace(/^.*\/|\.json$/g, '')))
  .filter((rig) => Object.values(rig.joints).every((v) => typeof v === 'string'));

const bare = (name: string): string => {
  const i = name.lastIndexOf(':');
  return (i < 0 ? name : name.slice(i + 1)).toLowerCase();
};

/** Indices of the mapped joints in `names` and the required names not found: exact names first, else a
 * case-insensitive match ignoring a `namespace:` prefix; a missing toe falls back to the foot's End Site. */
export function resolveRig(rig: RigMap, names: readonly string[]): { found: Map<string, number>; missing: string[] } {
  const exact = new Map<string, number>();
  names.forEach((n, i) => exact.set(n, i)); // the last of equal names, as a Python dict built in order
  const loose = new Map<string, number>();
  names.forEach((n, i) => { if (!loose.has(bare(n))) loose.set(bare(n), i); });
  const found = new Map<string, number>();
  const missing: string[] = [];
  for (const [key, target] of Object.entries(rig.joints)) {
    const optional = OPTIONAL_KEYS.includes(key);
    if (typeof target === 'number') {
      if (target >= 0 && target < names.length) found.set(key, target);
      else if (!optional) missing.push(`${key}=#${target}`);
      continue;
    }
    let idx = exact.get(target) ?? loose.get(bare(target));
    const ankle = key.replace('_toe', '_ankle');
    if (idx === undefined && key.endsWith('_toe') && found.has(ankle)) idx = exact.get(`${names[found.get(ankle)!]}_End`);
    if (idx === undefined) {
      if (!optional) missing.push(target);
    } else {
      found.set(key, idx);
    }
  }
  return { found, missing };
}

const LISTED_JOINTS = 60;

/** The map covering every required joint with the most exact names (then the most namespace agreement, then
 * file order); RigMapError with the closest maps' missing joints and the file's own joints otherwise. */
export function chooseRigMap(names: readonly string[], isEndSite: readonly boolean[], maps: readonly RigMap[] = BUILTIN_RIG_MAPS): { rig: RigMap; found: Map<string, number> } {
  const exactNames = new Set(names);
  let best: { score: [number, number, number]; rig: RigMap; found: Map<string, number> } | null = null;
  const report: { n: number; name: string; missing: string[] }[] = [];
  maps.forEach((rig, k) => {
    const { found, missing } = resolveRig(rig, names);
    if (missing.length > 0) {
      report.push({ n: missing.length, name: rig.name, missing });
      return;
    }
    const nExact = Object.values(rig.joints).filter((v) => typeof v === 'string' && exactNames.has(v)).length;
    const nNs = Object.entries(rig.joints).filter(([key, v]) => found.has(key) && typeof v === 'string'
      && v.includes(':') === names[found.get(key)!].includes(':')).length;
    const score: [number, number, number] = [-nExact, -nNs, k];
    if (!best || score[0] < best.score[0] || (score[0] === best.score[0] && (score[1] < best.score[1] || (score[1] === best.score[1] && score[2] < best.score[2])))) {
      best = { score, rig, found };
    }
  });
  if (best) return { rig: (best as { rig: RigMap }).rig, found: (best as { found: Map<string, number> }).found };
  report.sort((a, b) => a.n - b.n || a.name.localeCompare(b.name));
  const own = names.filter((_, i) => !isEndSite[i]);
  const listed = own.slice(0, LISTED_JOINTS).join(', ') + (own.length > LISTED_JOINTS ? `, ... (+${own.length - LISTED_JOINTS} more)` : '');
  const closest = report.slice(0, 3).map((r) => `${r.name} lacks ${r.missing.join(', ')}`).join('; ');
  throw new RigMapError(`No rig map covers this skeleton (${closest}). The file's ${own.length} joints: ${listed}. `
    + 'Built-in maps: ' + maps.map((m) => m.name).join(', ') + ' (contracts/rigs; see docs/dataset.md, Rig maps).');
}
