// The widget's library build (docs/widget.md): <motion-scribe> as ES modules beside the app, into
// dist/widget/ (`npm run build` runs this after the app's build). No React: the element is plain DOM.
import { readFileSync } from 'node:fs';
import { defaultClientConditions, defineConfig } from 'vite';
import { precompiledAjv } from './scripts/lib/precompiled-ajv.mjs';

const { version } = JSON.parse(readFileSync(new URL('./package.json', import.meta.url), 'utf8')) as { version: string };

export default defineConfig({
  // The models and ORT's WASM are not the widget's: they come from the app's build (dist/models, dist/ort).
  publicDir: false,
  // Every URL the build writes (the worker's, the lazy chunks') relative to the module that uses it.
  base: './',
  define: { __MOTION_SCRIBE_VERSION__: JSON.stringify(version) },
  // As the app's config: ORT's "extern wasm" build fetches ort-wasm-simd-threaded.{mjs,wasm} from wasmPaths.
  resolve: { conditions: ['onnxruntime-web-use-extern-wasm', ...defaultClientConditions] },
  // Ajv's validators compiled at build time, so pages with a Content Security Policy need no 'unsafe-eval'.
  plugins: [precompiledAjv()],
  worker: { format: 'es', plugins: () => [precompiledAjv()] },
  build: {
    outDir: 'dist/widget',
    emptyOutDir: true,
    target: 'es2022',
    minify: true,
    chunkSizeWarningLimit: 4096,
    lib: {
      entry: { 'motion-scribe': 'web/widget/index.ts', 'motion-scribe-embed': 'web/widget/embed.ts' },
      formats: ['es'],
      fileName: (_format, name) => `${name}.js`,
    },
    rolldownOptions: {
      output: {
        // Shared chunks beside the entries: the element finds models/ and ort/ from its own URL (../).
        chunkFileNames: '[name]-[hash].js',
        // Loaded by a script tag, not re-bundled: minify fully (Vite's lib mode keeps whitespace for bundlers).
        minify: true,
        postBanner: `/*! motion-scribe ${version} | MotionScribe widget | docs/widget.md */`,
      },
    },
  },
});
