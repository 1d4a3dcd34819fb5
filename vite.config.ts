import { createHash } from 'node:crypto';
import { readFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import path from 'node:path';
import { defaultClientConditions, defineConfig, type Plugin } from 'vite';
import react from '@vitejs/plugin-react';
import { VitePWA } from 'vite-plugin-pwa';
import { contentSecurityPolicy } from './scripts/lib/csp.mjs';
import { precompiledAjv } from './scripts/lib/precompiled-ajv.mjs';
import { precompressedFiles } from './scripts/lib/precompressed.mjs';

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
// The asyncify pair is the WebGPU build's (session.ts: ExecutionProvider), fetched only when a page asks for WebGPU.
const ORT_FILES = {
  'ort-wasm-simd-threaded.wasm': 'application/wasm', 'ort-wasm-simd-threaded.mjs': 'text/javascript',
  'ort-wasm-simd-threaded.asyncify.wasm': 'application/wasm', 'ort-wasm-simd-threaded.asyncify.mjs': 'text/javascript',
};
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

// The service worker (workbox, generated at build time): the app shell (HTML, JS, CSS, ORT's WASM, the bundle and
// clip lists) precached by content revision, so a second visit starts without the network and works offline.
// Bundle files are not its: the engine keeps each one it checked against the manifest's sha256 in Cache Storage
// (web/engine/loader.ts), so a first visit caches only what it used. It is registered after the first motion
// (web/app/serviceWorker.ts), not during the first visit's model downloads, and answers navigations to the app
// itself only (embed.html and the widget demo are their own pages). Everything it fetches and serves is
// same-origin, with the headers the server sent (COOP/COEP, the CSP), so the page stays cross-origin isolated.
function serviceWorker(): Plugin[] {
  return VitePWA({
    injectRegister: false,
    registerType: 'autoUpdate',
    manifest: false,
    workbox: {
      // With the bundle list and the clip list (small, part of the build), not the bundles' own folders.
      globPatterns: ['**/*.{html,js,css,svg,mjs,wasm}', 'models/index.json', 'data/*.json'],
      // Nor the WebGPU build's 27 MB WASM, which only a page asking for WebGPU fetches.
      globIgnores: ['models/*/**/*', 'widget/**', 'widget-demo*', 'embed.html', 'ort/*.asyncify.*'],
      maximumFileSizeToCacheInBytes: 32 * 1024 * 1024,
      navigateFallback: 'index.html',
      // Workbox matches path and query: the app's links carry their settings in the query (shareUrl.ts).
      navigateFallbackAllowlist: [/^\/(index\.html)?(\?.*)?$/],
      clientsClaim: true,
      skipWaiting: true,
      cleanupOutdatedCaches: true,
    },
  });
}

export default defineConfig({
  // Ajv's validators compiled at build time: the policy has no 'unsafe-eval' (scripts/lib/precompiled-ajv.mjs).
  plugins: [react(), ortWasm(), cspMeta(), precompiledAjv(), serviceWorker(), precompressedFiles()],
  // ORT's "extern wasm" builds load ort-wasm-simd-threaded.{mjs,wasm} from wasmPaths at run time instead of
  // embedding `new URL('*.wasm', import.meta.url)`, which would make Vite emit extra 14-27 MB copies.
  resolve: { conditions: ['onnxruntime-web-use-extern-wasm', ...defaultClientConditions] },
  server: { headers: { ...isolationHeaders, 'Content-Security-Policy': devPolicy } },
  preview: { headers: { ...isolationHeaders, 'Content-Security-Policy': contentSecurityPolicy() } },
  worker: { format: 'es', plugins: () => [precompiledAjv()] },
  optimizeDeps: { exclude: ['onnxruntime-web'] },
  build: { target: 'es2022', chunkSizeWarningLimit: 4096 },
});
