// Ajv validators compiled at build time (Ajv's "standalone validation code"), so the app runs under a Content
// Security Policy without 'unsafe-eval': Ajv's compile() builds each validator with new Function(), which the
// policy (scripts/lib/csp.mjs) refuses. In the browser builds (vite.config.ts, vite.widget.config.ts, their
// workers too) an `import Ajv from 'ajv'` in our code gets this module's Ajv instead, whose compile(schema)
// returns the validator compiled here for the contract schema with that $id, with the same options; Vitest
// and Node keep the real Ajv. A schema or option not compiled here is refused by name, never validated loosely.
import { readFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import Ajv from 'ajv';
import standaloneCode from 'ajv/dist/standalone/index.js';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const SCHEMAS = ['contracts/manifest.schema.json', 'contracts/motion.schema.json', 'contracts/rig-map.schema.json'];
/** The options every Ajv in web/ is made with. */
const OPTIONS = { allErrors: true, strict: true };
const ID = '\0motionscribe-precompiled-ajv';

function moduleCode() {
  const ajv = new Ajv({ ...OPTIONS, code: { source: true, esm: true } });
  const ids = SCHEMAS.map((file) => {
    const schema = JSON.parse(readFileSync(path.join(ROOT, file), 'utf8'));
    ajv.addSchema(schema);
    return schema.$id;
  });
  // Ajv's runtime helpers (ucs2length for string lengths) stay CommonJS requires in its ESM output: imported here,
  // by file name, as Node's ESM resolution wants.
  const validators = standaloneCode(ajv, Object.fromEntries(ids.map((id, i) => [`validator${i}`, id])))
    .replace(/const (\w+) = require\("([^"]+)"\)\.default;/g, 'import $1_module from "$2.js";const $1 = $1_module.default ?? $1_module;');
  if (/\brequire\(/.test(validators)) throw new Error('precompiled-ajv: the validators require a module this plugin does not import');
  return `${validators}
const byId = {${ids.map((id, i) => `${JSON.stringify(id)}: validator${i}`).join(', ')}};
const OPTIONS = ${JSON.stringify(OPTIONS)};
export default class Ajv {
  constructor(options) {
    if (JSON.stringify(options) !== JSON.stringify(OPTIONS)) throw new Error('Ajv here has validators precompiled with ' + JSON.stringify(OPTIONS) + ' (scripts/lib/precompiled-ajv.mjs), not ' + JSON.stringify(options));
  }
  compile(schema) {
    const validate = byId[schema && schema.$id];
    if (!validate) throw new Error('No precompiled validator for schema ' + (schema && schema.$id) + ': add it to scripts/lib/precompiled-ajv.mjs');
    return validate;
  }
}
`;
}

export function precompiledAjv() {
  return {
    name: 'motionscribe-precompiled-ajv',
    enforce: 'pre',
    resolveId(id, importer) {
      if (id === 'ajv' && importer && !importer.includes('/node_modules/')) return ID;
      return null;
    },
    load(id) {
      if (id !== ID) return null;
      for (const file of SCHEMAS) this.addWatchFile(path.join(ROOT, file));
      return moduleCode();
    },
  };
}
