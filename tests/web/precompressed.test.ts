// The build's gzipped copies of model graphs and ORT's WASM, and which requests `vite preview` answers with them
// (scripts/lib/precompressed.mjs).
import { mkdirSync, mkdtempSync, readFileSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import path from 'node:path';
import { gunzipSync } from 'node:zlib';
import { describe, expect, it } from 'vitest';
import { precompressedFor, writePrecompressed } from '../../scripts/lib/precompressed.mjs';

function build(): string {
  const out = mkdtempSync(path.join(tmpdir(), 'precompressed-'));
  const files: Record<string, string> = {
    'models/bandai/generator.onnx': 'graph bytes '.repeat(200),
    'models/bandai/manifest.json': '{"a": 1}',
    'models/minilm/tokenizer.txt': 'not a listed type',
    'ort/ort-wasm-simd-threaded.wasm': 'wasm bytes '.repeat(100),
    'assets/index.js': 'console.log(1)',
    'secret.onnx': 'outside the folders',
  };
  for (const [name, text] of Object.entries(files)) {
    mkdirSync(path.dirname(path.join(out, name)), { recursive: true });
    writeFileSync(path.join(out, name), text);
  }
  return out;
}

const get = (url: string, encoding = 'gzip, deflate, br') => ({ method: 'GET', url, headers: { 'accept-encoding': encoding } });

describe('precompressed files', () => {
  it('writes a gzip beside each model graph and the WASM, whose contents are the file', () => {
    const out = build();
    const written = writePrecompressed(out).map((f) => path.relative(out, f)).sort();
    expect(written).toEqual(['models/bandai/generator.onnx.gz', 'ort/ort-wasm-simd-threaded.wasm.gz']);
    for (const gz of written) {
      expect(gunzipSync(readFileSync(path.join(out, gz)))).toEqual(readFileSync(path.join(out, gz.slice(0, -3))));
    }
  });

  it('answers a GET that accepts gzip, with the type of the file', () => {
    const out = build();
    writePrecompressed(out);
    expect(precompressedFor(out, '/', get('/models/bandai/generator.onnx?v=2'))).toEqual(
      { file: path.join(out, 'models/bandai/generator.onnx.gz'), type: 'application/octet-stream' });
    expect(precompressedFor(out, '/', get('/ort/ort-wasm-simd-threaded.wasm'))?.type).toBe('application/wasm');
    expect(precompressedFor(out, '/app/', get('/app/models/bandai/generator.onnx'))?.type).toBe('application/octet-stream');
  });

  it('leaves every other request to the server', () => {
    const out = build();
    writePrecompressed(out);
    expect(precompressedFor(out, '/', { ...get('/models/bandai/generator.onnx'), method: 'HEAD' })).toBeNull();
    expect(precompressedFor(out, '/', get('/models/bandai/generator.onnx', 'br'))).toBeNull();
    expect(precompressedFor(out, '/', { method: 'GET', url: '/models/bandai/generator.onnx', headers: {} })).toBeNull();
    expect(precompressedFor(out, '/', get('/models/minilm/tokenizer.txt'))).toBeNull();
    expect(precompressedFor(out, '/', get('/models/bandai/manifest.json'))).toBeNull();
    expect(precompressedFor(out, '/', get('/assets/index.js'))).toBeNull();
    expect(precompressedFor(out, '/', get('/models/../secret.onnx'))).toBeNull();
    expect(precompressedFor(out, '/', get('/models/%2e%2e/secret.onnx'))).toBeNull();
    expect(precompressedFor(out, '/', get('/models/%E0%A4%A.onnx'))).toBeNull();
    expect(precompressedFor(out, '/app/', get('/models/bandai/generator.onnx'))).toBeNull();
  });

  it('sends nothing for a file the build did not compress, or that is gone', () => {
    const out = build();
    expect(precompressedFor(out, '/', get('/models/bandai/generator.onnx'))).toBeNull();
    writePrecompressed(out);
    writeFileSync(path.join(out, 'models/bandai/old.onnx.gz'), 'stale');
    expect(precompressedFor(out, '/', get('/models/bandai/old.onnx'))).toBeNull();
  });
});
