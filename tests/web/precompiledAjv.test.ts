// The validators the browser builds run (scripts/lib/precompiled-ajv.mjs: Ajv's standalone code, compiled at build
// time so the Content Security Policy needs no 'unsafe-eval') decide and report exactly as Ajv compiling the same
// schema at run time does, which is what Vitest runs everywhere else.
import { mkdirSync, readFileSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { pathToFileURL } from 'node:url';
import Ajv from 'ajv';
import fc from 'fast-check';
import { beforeAll, describe, expect, it } from 'vitest';
import { precompiledAjv } from '../../scripts/lib/precompiled-ajv.mjs';

const ROOT = path.resolve(__dirname, '../..');
const readJson = (file: string) => JSON.parse(readFileSync(path.join(ROOT, file), 'utf8'));
const SCHEMAS = ['contracts/manifest.schema.json', 'contracts/motion.schema.json', 'contracts/rig-map.schema.json'];
type Validate = ((data: unknown) => boolean) & { errors?: unknown };

let Precompiled: new (options: object) => { compile(schema: object): Validate };

beforeAll(async () => {
  const plugin = precompiledAjv() as unknown as { resolveId(id: string, importer: string): string; load(this: { addWatchFile(): void }, id: string): string };
  const code = plugin.load.call({ addWatchFile() {} }, plugin.resolveId('ajv', path.join(ROOT, 'web/contracts/manifest.ts')));
  // Inside the repository, so its import of Ajv's runtime helpers resolves from node_modules.
  const dir = path.join(ROOT, 'node_modules/.cache/precompiled-ajv-test');
  mkdirSync(dir, { recursive: true });
  const file = path.join(dir, `validators-${process.pid}.mjs`);
  writeFileSync(file, code);
  Precompiled = (await import(pathToFileURL(file).href)).default;
});

/** Both validators' verdict and errors on `data`. */
function both(schema: object, data: unknown) {
  const runtime = new Ajv({ allErrors: true, strict: true }).compile(schema) as Validate;
  const built = new Precompiled({ allErrors: true, strict: true }).compile(schema);
  const copy = structuredClone(data);
  return [[runtime(data), runtime.errors ?? null], [built(copy), built.errors ?? null]];
}

describe('precompiled Ajv validators', () => {
  const manifest = readJson('public/models/fixtures/manifest.json');
  const rig = readJson('contracts/rigs/cmu.json');
  const samples: [string, unknown][] = [['manifest.schema.json', manifest], ['rig-map.schema.json', rig]];
  for (const key of Object.keys(manifest)) {
    const { [key]: _dropped, ...rest } = manifest;
    samples.push(['manifest.schema.json', rest], ['manifest.schema.json', { ...manifest, [key]: null }]);
  }
  for (const key of Object.keys(rig)) samples.push(['rig-map.schema.json', { ...rig, [key]: 7 }]);
  for (const c of readJson('tests/fixtures/bad_manifests.json').cases as { manifest?: unknown }[]) {
    if (c.manifest !== undefined) samples.push(['manifest.schema.json', c.manifest]);
  }

  it.each(samples.map(([schema, data], i) => [i, schema, data] as const))('case %i (%s) is judged alike', (_i, schema, data) => {
    const [runtime, built] = both(readJson(`contracts/${schema}`), data);
    expect(built).toEqual(runtime);
  });

  it('judges arbitrary JSON alike, for every schema', () => {
    for (const file of SCHEMAS) {
      const schema = readJson(file);
      fc.assert(fc.property(fc.jsonValue(), (data) => {
        const [runtime, built] = both(schema, data);
        expect(built).toEqual(runtime);
      }), { numRuns: 100, seed: 21 });
    }
  });

  it('refuses another schema or other options by name', () => {
    expect(() => new Precompiled({ allErrors: false, strict: true })).toThrow(/precompiled with \{"allErrors":true,"strict":true\}/);
    expect(() => new Precompiled({ allErrors: true, strict: true }).compile({ $id: 'https://example.com/other.json' })).toThrow(/No precompiled validator for schema https:\/\/example.com\/other.json/);
  });
});
