// A model bundle's manifest.json: types, validation against contracts/manifest.schema.json (the one
// source of truth), the cross-field rules a JSON Schema cannot say, and the list of files it names.
// It reads nothing itself: the engine fetches the manifest and checks the files (engine/manifestLoader.ts).
import Ajv, { type ErrorObject } from 'ajv';
import schema from '../../contracts/manifest.schema.json';

export type Dtype = 'float32' | 'int64' | 'int32' | 'bool';
export interface TensorSpec { name: string; dtype: Dtype; shape: (number | string)[] }
export interface OnnxFile {
  file: string; sha256: string; bytes: number; opset?: number;
  inputs: TensorSpec[]; outputs: TensorSpec[];
}
/** Size and sha256 of a file that is not an ONNX graph (the text tokenizer's files). */
export interface FileSum { file: string; sha256: string; bytes: number }
export interface TokenizerSpec {
  id: string; kind: 'conv1d' | 'conv2d' | 'joint2d'; codebook_size: number; downsample: number;
  columns: number; joint_groups?: number[][]; parameters?: number; encoder: OnnxFile; decoder: OnnxFile;
}
export interface GeneratorDefaults {
  temperature?: number; top_k?: number; top_p?: number; guidance_scale?: number; steps?: number;
  min_length_quantile?: number;
}
export interface GeneratorSpec {
  id: string; title: string; kind: 'autoregressive' | 'masked'; tokenizer: string;
  special_tokens: Record<string, number>; max_tokens: number; parameters?: number;
  cache?: { layers: number; heads: number; length: number; head_dim: number };
  /** autoregressive: the step graph; text_onnx: the text graph run once per generation (contracts/README.md). */
  onnx: OnnxFile; text_onnx?: OnnxFile; length_estimator?: OnnxFile; defaults: GeneratorDefaults;
}
export interface Manifest {
  schema_version: 1; id: string; title: string; description?: string; fixture?: boolean; skeleton: 'coco18';
  motion: {
    fps: number; max_frames: number; min_frames?: number; joints: 18;
    normalisation: { origin: string; unit: string; y_axis: 'down' | 'up'; mean?: number[][]; std?: number[][] };
  };
  text_encoder: {
    name: string; tokenizer_dir: string; max_tokens: number; hidden_size: number; pooling: 'mean'; onnx: OnnxFile;
    tokenizer_files?: FileSum[];
  };
  tokenizers: TokenizerSpec[];
  generators: GeneratorSpec[];
  metrics?: { source?: string; values?: Record<string, number> };
  /** The "Understood as" file beside the manifest (engine/understanding.ts). */
  understanding?: FileSum;
  provenance: {
    data: string; licence: string; commercial_use: boolean; citation?: string; created?: string;
    code_version?: string; notes?: string;
  };
}

export class ManifestError extends Error {
  constructor(readonly file: string, readonly problems: string[]) {
    super(`${file}: ${problems.length === 1 ? problems[0] : `\n  - ${problems.join('\n  - ')}`}`);
    this.name = 'ManifestError';
  }
}

const ajv = new Ajv({ allErrors: true, strict: true });
const validateSchema = ajv.compile<Manifest>(schema);

function describe(error: ErrorObject): string {
  const at = error.instancePath === '' ? 'the manifest' : `field ${error.instancePath}`;
  switch (error.keyword) {
    case 'required': return `${at} is missing required field "${error.params.missingProperty}"`;
    case 'additionalProperties': return `${at} has unknown field "${error.params.additionalProperty}"`;
    case 'enum': return `${at} must be one of ${(error.params.allowedValues as unknown[]).map((v) => JSON.stringify(v)).join(', ')}`;
    case 'const': return `${at} must be ${JSON.stringify(error.params.allowedValue)}`;
    default: return `${at} ${error.message ?? 'is invalid'}`;
  }
}

/** The manifest schema_version this app reads. */
export const SCHEMA_VERSION = 1;

/** Validates parsed JSON as a manifest; `file` names it in error messages. */
export function validateManifest(json: unknown, file: string): Manifest {
  // Said first and alone: a newer format's other differences would only bury it.
  const version = (json as { schema_version?: unknown } | null)?.schema_version;
  if (version !== undefined && version !== SCHEMA_VERSION) {
    throw new ManifestError(file, [`has schema_version ${JSON.stringify(version)}, and this app reads schema_version ${SCHEMA_VERSION} `
      + 'manifests only: the bundle was written for another version of MotionScribe']);
  }
  if (!validateSchema(json)) {
    // oneOf/anyOf failures repeat their branches' errors; the branch errors already say what is wrong.
    const errors = (validateSchema.errors ?? []).filter((e) => e.keyword !== 'oneOf' && e.keyword !== 'anyOf');
    throw new ManifestError(file, [...new Set(errors.map(describe))].slice(0, 8));
  }
  const problems = crossFieldProblems(json);
  if (problems.length) throw new ManifestError(file, problems);
  return json;
}

const REQUIRED_SPECIALS = { autoregressive: ['end', 'begin', 'pad'], masked: ['mask', 'pad'] } as const;

function crossFieldProblems(m: Manifest): string[] {
  const problems: string[] = [];
  const sums = m.text_encoder.tokenizer_files;
  for (const name of sums ? TOKENIZER_FILE_NAMES : []) {
    if (!sums!.some((f) => f.file === name)) problems.push(`field /text_encoder/tokenizer_files has no entry for ${name}`);
  }
  const duplicates = (ids: string[]) => ids.filter((id, i) => ids.indexOf(id) !== i);
  for (const id of duplicates(m.tokenizers.map((t) => t.id))) problems.push(`tokenizer id "${id}" is used twice`);
  for (const id of duplicates(m.generators.map((g) => g.id))) problems.push(`generator id "${id}" is used twice`);
  m.generators.forEach((g, i) => {
    const at = `field /generators/${i} ("${g.id}")`;
    const tokenizer = m.tokenizers.find((t) => t.id === g.tokenizer);
    if (!tokenizer) {
      problems.push(`${at} names tokenizer "${g.tokenizer}", which is not in /tokenizers`);
      return;
    }
    const codes = tokenizer.codebook_size;
    for (const name of REQUIRED_SPECIALS[g.kind]) {
      const id = g.special_tokens[name];
      if (id === undefined) problems.push(`${at} is missing special_tokens.${name}`);
      else if (id < codes) problems.push(`${at} special_tokens.${name} = ${id} collides with codes 0..${codes - 1}`);
    }
    if (g.kind === 'autoregressive') {
      if (!g.cache) problems.push(`${at} is autoregressive but has no "cache"`);
      else if (g.cache.length !== g.max_tokens + 1) {
        problems.push(`${at} cache.length ${g.cache.length} is not max_tokens + 1 (${g.max_tokens + 1})`);
      }
      if (!g.text_onnx) problems.push(`${at} is autoregressive but has no "text_onnx"`);
      if (tokenizer.columns !== 1) problems.push(`${at} is autoregressive but its tokenizer has ${tokenizer.columns} columns`);
    } else {
      if (g.cache) problems.push(`${at} is masked but has a "cache" (autoregressive only)`);
      if (g.text_onnx) problems.push(`${at} is masked but has a "text_onnx" (autoregressive only)`);
    }
  });
  return problems;
}

/** `sha256`: set for the text tokenizer's files when the manifest has them (ONNX sums are checked as each graph loads). */
export interface BundleFile { role: string; file: string; bytes?: number; sha256?: string }

/** The text tokenizer's files in text_encoder.tokenizer_dir, as transformers.js reads them. */
export const TOKENIZER_FILE_NAMES = ['tokenizer.json', 'tokenizer_config.json'] as const;

/** Every file the manifest names (paths relative to the bundle folder), with the size it should have. */
export function bundleFiles(m: Manifest): BundleFile[] {
  const tokenizerFile = (role: string, name: string): BundleFile => {
    const sum = m.text_encoder.tokenizer_files?.find((f) => f.file === name);
    return { role, file: joinRelative(m.text_encoder.tokenizer_dir, name), bytes: sum?.bytes, sha256: sum?.sha256 };
  };
  const files: BundleFile[] = [
    { role: 'text encoder', file: m.text_encoder.onnx.file, bytes: m.text_encoder.onnx.bytes },
    tokenizerFile('text tokenizer', 'tokenizer.json'),
    tokenizerFile('text tokenizer config', 'tokenizer_config.json'),
  ];
  for (const t of m.tokenizers) {
    files.push({ role: `tokenizer "${t.id}" encoder`, file: t.encoder.file, bytes: t.encoder.bytes });
    files.push({ role: `tokenizer "${t.id}" decoder`, file: t.decoder.file, bytes: t.decoder.bytes });
  }
  for (const g of m.generators) {
    files.push({ role: `generator "${g.id}"`, file: g.onnx.file, bytes: g.onnx.bytes });
    if (g.text_onnx) files.push({ role: `generator "${g.id}" text graph`, file: g.text_onnx.file, bytes: g.text_onnx.bytes });
    if (g.length_estimator) {
      files.push({ role: `generator "${g.id}" length estimator`, file: g.length_estimator.file, bytes: g.length_estimator.bytes });
    }
  }
  if (m.understanding) files.push({ role: 'understanding', ...m.understanding });
  return files;
}

function joinRelative(dir: string, name: string): string {
  return dir === '' || dir === '.' ? name : `${dir.replace(/\/+$/, '')}/${name}`;
}

/** Parses and validates a manifest's text; `file` names it in error messages. */
export function parseManifest(text: string, file: string): Manifest {
  let json: unknown;
  try {
    json = JSON.parse(text);
  } catch (err) {
    throw new ManifestError(file, [`is not valid JSON (${(err as Error).message})`]);
  }
  return validateManifest(json, file);
}
