// The Content Security Policy the app, the widget's pages and the embed are served with (docs/widget.md,
// "Content Security Policy"): vite.config.ts sends it as a header and writes it into the built index.html,
// public/embed.html and public/widget-demo.html carry it as a <meta> (tests/web/csp.test.ts holds them to it),
// and e2e/privacy.spec.ts runs a whole session under it, failing on any violation.
//
// Scripts, workers and connections come from our own origin only (a module worker's imports count as worker-src).
// 'wasm-unsafe-eval' lets ONNX Runtime compile its WebAssembly: without it, no model runs (tried: ORT then reports
// "no available backend"). Nothing needs 'unsafe-eval' since Ajv's validators are compiled at build time
// (precompiled-ajv.mjs). Styles may be inline (React's style attributes, the widget's shadow-root <style>); they
// load nothing. Exports are saved from blob: URLs as downloads, which no directive governs.
export const CSP_DIRECTIVES = {
  'default-src': ["'self'"],
  'script-src': ["'self'", "'wasm-unsafe-eval'"],
  'worker-src': ["'self'"],
  'connect-src': ["'self'"],
  'style-src': ["'self'", "'unsafe-inline'"],
  'object-src': ["'none'"],
  'base-uri': ["'self'"],
  'form-action': ["'self'"],
};

/** The policy as a header or <meta> value; `extraScripts` adds sources to script-src (the dev server's inline React preamble). */
export function contentSecurityPolicy(extraScripts = []) {
  return Object.entries(CSP_DIRECTIVES)
    .map(([name, sources]) => [name, ...sources, ...(name === 'script-src' ? extraScripts : [])].join(' '))
    .join('; ');
}
