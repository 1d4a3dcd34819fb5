// The element's shadow style sheet. The host page styles it only through these custom properties and the
// parts named in the template (::part(canvas), ::part(controls), ...); its own rules never leave the shadow.
export const STYLES = `
:host {
  display: inline-block;
  position: relative;
  width: 300px;
  height: 300px;
  overflow: hidden;
  vertical-align: top;
  background: var(--motion-scribe-background, #000);
  color: var(--motion-scribe-color, #f2f2f2);
  font: var(--motion-scribe-font, 13px/1.35 system-ui, sans-serif);
}
:host([hidden]) { display: none; }
.frame { all: initial; display: block; position: relative; box-sizing: border-box; width: 100%; height: 100%;
  min-width: 120px; min-height: 120px; background: var(--motion-scribe-background, #000);
  color: var(--motion-scribe-color, #f2f2f2); font: var(--motion-scribe-font, 13px/1.35 system-ui, sans-serif); }
/* A page that makes the host inline (display: inline, a global all: unset) cannot size it: keep the default box. */
.frame.inline-host { display: inline-block; vertical-align: top; width: 300px; height: 300px; }
canvas { display: block; position: absolute; inset: 0; width: 100%; height: 100%; object-fit: contain; }
.poster { position: absolute; inset: 0; width: 100%; height: 100%; object-fit: var(--motion-scribe-poster-fit, cover); }
.status, .error { position: absolute; left: 8px; right: 8px; top: 8px; margin: 0; padding: 6px 8px; border-radius: 4px; }
.status { background: var(--motion-scribe-status-background, rgba(0, 0, 0, 0.6)); }
.error { background: var(--motion-scribe-error-background, #5c1111); color: var(--motion-scribe-error-color, #fff); white-space: pre-wrap; }
.controls { position: absolute; left: 0; right: 0; bottom: 0; display: flex; gap: 8px; align-items: center; padding: 6px 8px;
  background: var(--motion-scribe-controls-background, rgba(0, 0, 0, 0.55)); }
.controls button { font: inherit; color: inherit; background: var(--motion-scribe-accent, #2f6fde); border: 0; border-radius: 4px;
  min-width: 2.4em; padding: 4px 8px; cursor: pointer; }
.controls button:disabled { opacity: 0.5; cursor: default; }
.controls input { flex: 1; min-width: 40px; accent-color: var(--motion-scribe-accent, #2f6fde); }
.time { font-variant-numeric: tabular-nums; white-space: nowrap; }
[hidden] { display: none !important; }
`;

export const TEMPLATE = `
<div class="frame" part="frame">
  <canvas part="canvas" role="img" aria-label="Generated motion"></canvas>
  <img class="poster" part="poster" alt="" hidden>
  <p class="status" part="status" role="status"></p>
  <p class="error" part="error" role="alert" hidden></p>
  <div class="controls" part="controls" hidden>
    <button type="button" part="play-button" aria-label="Play" disabled>&#9654;</button>
    <input type="range" part="scrubber" aria-label="Position" min="0" max="1" step="any" value="0" disabled>
    <span class="time" part="time">0.0 s</span>
  </div>
</div>
`;
