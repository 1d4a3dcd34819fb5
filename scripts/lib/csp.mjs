// The Content Security Policy the app, the widget's pages and the embed are served with (docs/widget.md,
// "Content Security Policy"): vite.config.ts sends it as a header and writes it into the built index.html,
// public/embed.html and public/widget-demo.html carry it as a <meta> (tests/web/csp.test.ts holds them to it),
// and e2e/privacy.spec.ts runs a whole session under it, failing on any violation.
//
// Scripts, workers and connections come from our own origin only. What the rest needs, found by running:
// - 'wasm-unsafe-eval': compiling ONNX Runtime's WebAssembly (without it, no model runs).
// - img-src data: blob:: PNG frames drawn from canvases, and the poster of a <motion-scribe>.
// - media-src blob:: the video export's preview of its own file.
// Styles may be inline (React's style attributes, the widget's shadow-root <style>); they load nothing.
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
