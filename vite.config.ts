import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { defaultClientConditions, defineConfig, type Plugin } from 'vite';
import react from '@vitejs/plugin-react';
import { contentSecurityPolicy } from './scripts/lib/csp.mjs';
import { precompiledAjv } from './scripts/lib/precompiled-ajv.mjs';

// Cross-origin isolation lets ORT use SharedArrayBuffer threads; everything we load is same-origin.
const isolationHeaders = {
  'Cross-Origin-Opener-Policy': 'same-origin',
  'Cross-Origin-Embedder-Policy': 'require-corp',
};

// The Content Security Policy (scripts/lib/csp.mjs) on every response, and as a <meta> in the built index.html
// (the header is what protects a deployment without these server settings; frame-ancestors only works as one).
// The dev server's index.html also runs @vitejs/plugin-react's inline preamble, allowed there by its hash.
const devPolicy = contentSecurityPolicy([`'sha256-${createHash('sha256').update(react.preambleCode.replace('__BASE__', '/')).digest('base64')}'`]);
function cspMeta(): Plugin {
  return {
    name: 'motionscribe-csp-meta',
    transformIndexHtml: (_html, ctx) => [{
      tag: 'meta', injectTo: 'head-prepend',
      attrs: { 'http-equiv': 'Content-Security-Policy', content: ctx.server ? devPolicy : contentSecurityPolicy() },
    }],
  };
}

// ORT's WASM runtime, served from our own origin at <base>ort/ (never a CDN): straight from
// node_modules on the dev server, emitted into the build for `vite preview` and deployment.
const ORT_FILES = { 'ort-wasm-simd-threaded.wasm': 'application/wasm', 'ort-wasm-simd-threaded.mjs': 'text/javascript' };
function ortWasm(): Plugin {
  const dist = path.dirname(createRequire(import.meta.url).resolve('onnxruntime-web/ort-wasm-simd-threaded.wasm'));
  return {
    name: 'motionscribe-ort-wasm',
    configureServer(server) {
      server.middlewares.use((req, res, next) => {
        const name = req.url?.split('?')[0].match(/\/ort\/([^/]+)$/)?.[1];
        if (!name || !(name in ORT_FILES)) return next();
        res.setHeader('Content-Type', ORT_FILES[name as keyof typeof ORT_FILES]);
        for (const [k, v] of Object.entries(isolationHeaders)) res.setHeader(k, v);
        res.end(readFileSync(path.join(dist, name)));
      });
    },
    generateBundle() {
      for (const name of Object.keys(ORT_FILES)) {
        this.emitFile({ type: 'asset', fileName: `ort/${name}`, source: readFileSync(path.join(dist, name)) });
      }
    },
  };
}

export default defineConfig({
  // Ajv's validators compiled at build time: the policy has no 'unsafe-eval' (scripts/lib/precompiled-ajv.mjs).
  plugins: [react(), ortWasm(), cspMeta(), precompiledAjv()],
  // ORT's "extern wasm" builds load ort-wasm-simd-threaded.{mjs,wasm} from wasmPaths at run time instead of
  // embedding `new URL('*.wasm', import.meta.url)`, which would make Vite emit extra 14-27 MB copies.
  resolve: { conditions: ['onnxruntime-web-use-extern-wasm', ...defaultClientConditions] },
  server: { headers: { ...isolationHeaders, 'Content-Security-Policy': devPolicy } },
  preview: { headers: { ...isolationHeaders, 'Content-Security-Policy': contentSecurityPolicy() } },
  worker: { format: 'es', plugins: () => [precompiledAjv()] },
  optimizeDeps: { exclude: ['onnxruntime-web'] },
  build: { target: 'es2022', chunkSizeWarningLimit: 4096 },
});
