// The shared contracts as the web side reads them: COCO-18 layout and manifest validation.
import { existsSync, readFileSync } from 'node:fs';
import path from 'node:path';
import { describe, expect, it } from 'vitest';
import coco18 from '../../contracts/coco18.json';
import { ManifestError, parseManifest, validateManifest, type Manifest } from '../../web/contracts/manifest';
import { JOINT_COLORS, JOINT_COUNT, JOINT_NAMES, LIMB_COLORS, LIMBS, MIRROR, VALUES_PER_FRAME, jointIndex } from '../../web/contracts/skeleton';
import { checkBundleFiles } from '../../web/engine/manifestLoader';
import { fileLoader } from './fileLoader';

const FIXTURE_MANIFEST = path.resolve(__dirname, '../../public/models/fixtures/manifest.json');

describe('COCO-18 skeleton', () => {
  it('has 18 joints, 17 limbs and a colour for each joint', () => {
    expect(JOINT_COUNT).toBe(18);
    expect(VALUES_PER_FRAME).toBe(36);
    expect(JOINT_NAMES).toEqual(coco18.joints);
    expect(new Set(JOINT_NAMES).size).toBe(18);
    expect(LIMBS).toHaveLength(17);
    expect(JOINT_COLORS).toHaveLength(18);
    expect(LIMB_COLORS).toHaveLength(17);
    for (const c of JOINT_COLORS) for (const v of c) expect(v >= 0 && v <= 255).toBe(true);
  });

  it('limbs join distinct joints and form one tree rooted at the neck', () => {
    const seen = new Set<number>([jointIndex('neck')]);
    for (const [a, b] of LIMBS) {
      expect(a).not.toBe(b);
      expect(seen.has(a)).toBe(true); // parents come before children in OpenPose's order
      expect(seen.has(b)).toBe(false);
      seen.add(b);
    }
    expect(seen.size).toBe(18);
  });

  it('mirror is an involution that swaps left and right names and maps limbs to limbs', () => {
    expect(MIRROR).toHaveLength(18);
    MIRROR.forEach((m, i) => {
      expect(MIRROR[m]).toBe(i);
      expect(JOINT_NAMES[m]).toBe(JOINT_NAMES[i].replace(/^(left|right)_/, (s) => (s === 'left_' ? 'right_' : 'left_')));
    });
    const limbKeys = new Set(LIMBS.map(([a, b]) => `${a}-${b}`));
    for (const [a, b] of LIMBS) expect(limbKeys.has(`${MIRROR[a]}-${MIRROR[b]}`)).toBe(true);
  });
});

const onnx = (file: string, bytes = 10) => ({ file, sha256: 'a'.repeat(64), bytes, inputs: [], outputs: [] });

function minimalManifest(): Manifest {
  return {
    schema_version: 1, id: 'tiny', title: 'Tiny', skeleton: 'coco18',
    motion: { fps: 20, max_frames: 40, joints: 18, normalisation: { origin: 'mid-hip', unit: 'height', y_axis: 'down' } },
    text_encoder: { name: 'minilm', tokenizer_dir: 'text', max_tokens: 16, hidden_size: 8, pooling: 'mean', onnx: onnx('text.onnx') },
    tokenizers: [{ id: 'vq', kind: 'conv1d', codebook_size: 6, downsample: 4, columns: 1, encoder: onnx('enc.onnx'), decoder: onnx('dec.onnx') }],
    generators: [{
      id: 'ar', title: 'AR', kind: 'autoregressive', tokenizer: 'vq', special_tokens: { end: 6, begin: 7, pad: 8 },
      max_tokens: 10, cache: { layers: 1, heads: 1, length: 11, head_dim: 4 }, onnx: onnx('ar.onnx'), text_onnx: onnx('ar_text.onnx'), defaults: {},
    }],
    provenance: { data: 'random', licence: 'CC0', commercial_use: true },
  };
}

// Cases shared with tests/python/test_manifest.py: each side must reject every one.
const REPO_ROOT = path.resolve(__dirname, '../..');
interface PatchOp { op: 'add' | 'replace' | 'remove' | 'copy'; path: string; from?: string; value?: unknown }
interface BadManifest { name: string; manifest?: unknown; patch?: PatchOp[]; expect: { python: string; web: string } }
const BAD_MANIFESTS: { base: string; cases: BadManifest[] } = JSON.parse(
  readFileSync(path.join(REPO_ROOT, 'tests/fixtures/bad_manifests.json'), 'utf8'),
);

type Json = Record<string, unknown> | unknown[];

function parentOf(doc: Json, pointer: string): [Json, string] {
  const parts = pointer.split('/').slice(1).map((p) => p.replace(/~1/g, '/').replace(/~0/g, '~'));
  const last = parts.pop()!;
  let node = doc;
  for (const part of parts) node = (node as Record<string, unknown>)[part] as Json;
  return [node, last];
}

/** The RFC 6902 operations the shared cases use: add, replace, remove, copy. */
function applyPatch(doc: Json, patch: PatchOp[]): Json {
  for (const op of patch) {
    const [parent, key] = parentOf(doc, op.path);
    if (op.op === 'remove') {
      if (Array.isArray(parent)) parent.splice(Number(key), 1);
      else delete parent[key];
      continue;
    }
    let value = op.value;
    if (op.op === 'copy') {
      const [source, sourceKey] = parentOf(doc, op.from!);
      value = (source as Record<string, unknown>)[sourceKey];
    }
    value = structuredClone(value);
    if (op.op === 'add' && Array.isArray(parent)) parent.splice(key === '-' ? parent.length : Number(key), 0, value);
    else (parent as Record<string, unknown>)[key] = value;
  }
  return doc;
}

function rejection(json: unknown): string {
  try {
    validateManifest(json, 'models/x/manifest.json');
  } catch (err) {
    expect(err).toBeInstanceOf(ManifestError);
    return (err as Error).message;
  }
  throw new Error('manifest was accepted');
}

describe('manifest validation', () => {
  it('accepts a minimal manifest', () => {
    expect(validateManifest(minimalManifest(), 'm.json').id).toBe('tiny');
  });

  it('accepts the fixture bundle, whose files all exist with the declared sizes', async () => {
    expect(existsSync(FIXTURE_MANIFEST), `${FIXTURE_MANIFEST} should exist (written by export/)`).toBe(true);
    const manifest = validateManifest(JSON.parse(readFileSync(FIXTURE_MANIFEST, 'utf8')), FIXTURE_MANIFEST);
    expect(manifest.fixture).toBe(true);
    await checkBundleFiles(manifest, FIXTURE_MANIFEST, fileLoader());
  });

  it('accepts a bundle of tokenizers only (no generators)', () => {
    const m = minimalManifest();
    m.generators = [];
    expect(validateManifest(m, 'm.json').generators).toEqual([]);
  });

  it.each(BAD_MANIFESTS.cases.map((c) => [c.name, c] as const))('rejects the shared bad manifest "%s", naming the file and what is wrong', (_name, c) => {
    const base = JSON.parse(readFileSync(path.join(REPO_ROOT, BAD_MANIFESTS.base), 'utf8'));
    const message = rejection(c.manifest !== undefined ? structuredClone(c.manifest) : applyPatch(base, c.patch ?? []));
    expect(message).toContain('models/x/manifest.json');
    expect(message).toContain(c.expect.web);
  });

  it('says which JSON is broken and where', () => {
    expect(() => parseManifest('{"schema_version": 1,', 'models/x/manifest.json')).toThrow(/models\/x\/manifest.json: is not valid JSON/);
  });

  it('reports missing files and wrong sizes by role and name', async () => {
    const dir = path.dirname(FIXTURE_MANIFEST);
    const m = validateManifest(JSON.parse(readFileSync(FIXTURE_MANIFEST, 'utf8')), FIXTURE_MANIFEST);
    m.text_encoder.onnx.bytes += 1;
    m.tokenizers[0].decoder.file = 'gone.onnx';
    const err = await checkBundleFiles(m, path.join(dir, 'manifest.json'), fileLoader()).catch((e: Error) => e);
    expect(err).toBeInstanceOf(ManifestError);
    expect((err as Error).message).toMatch(/text encoder file ".*" is \d+ bytes, the manifest says \d+/);
    expect((err as Error).message).toContain('decoder file "gone.onnx" is missing');
  });
});
