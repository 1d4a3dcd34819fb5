// Model graphs and ORT's WASM gzipped once at build time, and `vite preview` sending those copies.
//
// Vite's preview server compresses every response of a text-like or unknown type on every request, and it knows no
// type for .onnx: the 23 MB int8 text encoder cost 1.1 s of server CPU on an idle host (curl, against 0.08 s sent
// as it is) and several seconds beside a browser loading the page, the largest part of a cold visit's start. The
// int8 graphs compress by only a tenth, but sent as they are they would cost that tenth on every real network, so
// the build writes `<file>.gz` beside each (gzip level 9, as a static host with precompressed assets serves them)
// and the preview server answers a GET that accepts gzip with that file, Content-Encoding: gzip and the headers it
// gives everything else. The decoded bytes are the file's, checked by the engine against the manifest's sha256.
import { createReadStream, existsSync, readFileSync, readdirSync, statSync, writeFileSync } from 'node:fs';
import path from 'node:path';
import { gzipSync } from 'node:zlib';

/** Folders of the build and the types of the files in them that are precompressed. */
export const PRECOMPRESSED = {
  folders: ['models', 'ort'],
  // Not the JSON files: small, cheap to compress, and the engine revalidates the manifest on every visit, which
  // Vite's own static server answers with a 304.
  types: { '.onnx': 'application/octet-stream', '.wasm': 'application/wasm' },
};

/** Writes `<file>.gz` beside every precompressed file of a build; returns the files written. */
export function writePrecompressed(outDir) {
  const written = [];
  for (const folder of PRECOMPRESSED.folders) {
    const root = path.join(outDir, folder);
    if (!existsSync(root)) continue;
    for (const relative of readdirSync(root, { recursive: true })) {
      const file = path.join(root, relative);
      if (!(path.extname(file) in PRECOMPRESSED.types) || !statSync(file).isFile()) continue;
      writeFileSync(`${file}.gz`, gzipSync(readFileSync(file), { level: 9 }));
      written.push(`${file}.gz`);
    }
  }
  return written;
}

/**
 * The precompressed copy a request should get, or null: a GET for a file under one of the folders whose type is
 * listed, from a client that accepts gzip, whose `.gz` the build wrote. `base`: the app's base path.
 */
export function precompressedFor(outDir, base, request) {
  if (request.method !== 'GET' || !/\bgzip\b/.test(String(request.headers['accept-encoding'] ?? ''))) return null;
  const url = (request.url ?? '').split('?')[0];
  if (!url.startsWith(base)) return null;
  let relative;
  try {
    relative = path.posix.normalize(decodeURIComponent(url.slice(base.length)));
  } catch {
    return null;
  }
  const type = PRECOMPRESSED.types[path.posix.extname(relative)];
  if (!type || relative.startsWith('..') || !PRECOMPRESSED.folders.some((f) => relative.startsWith(`${f}/`))) return null;
  const original = path.join(outDir, relative);
  return existsSync(original) && existsSync(`${original}.gz`) ? { file: `${original}.gz`, type } : null;
}

/** The Vite plugin: writes the copies after a build, sends them from `vite preview`. */
export function precompressedFiles() {
  let outDir = '';
  return {
    name: 'motionscribe-precompressed-files',
    configResolved(config) {
      outDir = path.resolve(config.root, config.build.outDir);
    },
    writeBundle() {
      writePrecompressed(outDir);
    },
    configurePreviewServer(server) {
      const headers = server.config.preview.headers ?? {};
      server.middlewares.use((req, res, next) => {
        const copy = precompressedFor(outDir, server.config.base, req);
        if (!copy) return next();
        for (const [name, value] of Object.entries(headers)) res.setHeader(name, value);
        res.setHeader('Content-Type', copy.type);
        res.setHeader('Content-Encoding', 'gzip');
        res.setHeader('Content-Length', String(statSync(copy.file).size));
        res.setHeader('Vary', 'Accept-Encoding');
        createReadStream(copy.file).pipe(res);
      });
    },
  };
}
