// A bundle whose files do not match its manifest (issue #21 item 4), through the engine as the worker runs it:
// the shared bundle cases of tests/fixtures/bad_manifests.json (also run by tests/python/test_bundle_integrity.py)
// each fail with a typed error that says what is wrong and names the file. A broken generator loaded on first use
// leaves the bundle's other generator working, and an intact bundle still loads afterwards.
import { createHash } from 'node:crypto';
import { cpSync, mkdtempSync, readFileSync, rmSync, statSync, unlinkSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { afterAll, describe, expect, it } from 'vitest';
import { ManifestError, type Manifest, type OnnxFile } from '../../web/contracts/manifest';
import { Engine } from '../../web/engine/engine';
import { LoadError } from '../../web/engine/loader';
import { ModelLoadError } from '../../web/engine/session';
import { fileLoader } from './fileLoader';

const REPO_ROOT = path.resolve(__dirname, '../..');
const FIXTURES = path.join(REPO_ROOT, 'public/models/fixtures');
const NOT_ONNX = Buffer.from('this text is no ONNX graph\n'.repeat(40));

interface BundleCase {
  name: string;
  patch?: { op: 'replace' | 'add' | 'remove'; path: string; value?: unknown }[];
  damage?: { file: string; how: 'remove' | 'truncate' | 'flip' | 'not_onnx' };
  names?: string;
  expect: { python: string; web: string };
}
const CASES: BundleCase[] = JSON.parse(readFileSync(path.join(REPO_ROOT, 'tests/fixtures/bad_manifests.json'), 'utf8')).bundle_cases;

const load = (manifest: string) => Engine.load(manifest, { loader: fileLoader(), runtime: { numThreads: 1 } });
const scratch: string[] = [];
afterAll(() => scratch.forEach((d) => rmSync(d, { recursive: true, force: true })));

function patch(doc: Record<string, unknown>, ops: NonNullable<BundleCase['patch']>): void {
  for (const op of ops) {
    const parts = op.path.split('/').slice(1);
    const last = parts.pop()!;
    let node = doc as Record<string, unknown>;
    for (const part of parts) node = node[part] as Record<string, unknown>;
    if (op.op === 'remove') {
      if (Array.isArray(node)) node.splice(Number(last), 1);
      else delete node[last];
    } else node[last] = op.value;
  }
}

function onnxEntries(m: Manifest): OnnxFile[] {
  return [m.text_encoder.onnx, ...m.tokenizers.flatMap((t) => [t.encoder, t.decoder]),
    ...m.generators.flatMap((g) => [g.onnx, g.text_onnx, g.length_estimator].filter((e): e is OnnxFile => e !== undefined))];
}

function damage(dir: string, manifest: Manifest, how: NonNullable<BundleCase['damage']>): void {
  const file = path.join(dir, how.file);
  if (how.how === 'remove') unlinkSync(file);
  else if (how.how === 'truncate') writeFileSync(file, readFileSync(file).subarray(0, Math.floor(statSync(file).size / 2)));
  else if (how.how === 'flip') {
    const bytes = readFileSync(file);
    bytes[Math.floor(bytes.length / 2)] ^= 0xff;
    writeFileSync(file, bytes);
  } else {
    writeFileSync(file, NOT_ONNX);
    const entry = onnxEntries(manifest).find((e) => e.file === how.file)!;
    entry.sha256 = createHash('sha256').update(NOT_ONNX).digest('hex');
    entry.bytes = NOT_ONNX.length;
  }
}

/** Loads the bundle and every graph it names (generators and tokenizer decoders load on first use). */
async function loadEverything(manifestFile: string): Promise<{ error: unknown; engine: Engine | null }> {
  let engine: Engine;
  try {
    engine = await load(manifestFile);
  } catch (error) {
    return { error, engine: null };
  }
  for (const g of engine.manifest.generators) {
    const error = await engine.generator(g.id).then(() => null, (err: unknown) => err);
    if (error) return { error, engine };
  }
  for (const t of engine.manifest.tokenizers) {
    const error = await engine.tokenizer(t.id).then(() => null, (err: unknown) => err);
    if (error) return { error, engine };
  }
  return { error: null, engine };
}

describe('a bundle that does not match its manifest', () => {
  it.each(CASES.map((c) => [c.name, c] as const))('%s: refused with a message naming the file', async (_, c) => {
    const dir = mkdtempSync(path.join(tmpdir(), 'motionscribe-integrity-'));
    scratch.push(dir);
    cpSync(FIXTURES, dir, { recursive: true });
    const manifest = JSON.parse(readFileSync(path.join(dir, 'manifest.json'), 'utf8'));
    patch(manifest, c.patch ?? []);
    if (c.damage) damage(dir, manifest, c.damage);
    writeFileSync(path.join(dir, 'manifest.json'), JSON.stringify(manifest));

    const { error, engine } = await loadEverything(path.join(dir, 'manifest.json'));
    expect(error, 'the bundle loaded whole').not.toBeNull();
    expect([ManifestError, ModelLoadError, LoadError].some((type) => error instanceof type), String(error)).toBe(true);
    const message = (error as Error).message;
    expect(message).toContain(c.expect.web);
    expect(message).toContain(c.names ?? path.basename(c.damage!.file));

    // A generator that fails on first use takes nothing else down: the first one (loaded with the bundle) still generates.
    if (engine) {
      const first = engine.manifest.generators[0];
      const result = await engine.generate({ text: 'a person waves', generator: first.id, seconds: 1, seed: 1 });
      expect(result.frameCount).toBeGreaterThan(0);
    }
  });

  it('leaves nothing broken for the next bundle: the intact fixture bundle loads whole', async () => {
    const { error } = await loadEverything(path.join(FIXTURES, 'manifest.json'));
    expect(error).toBeNull();
  });
});
