// <motion-scribe>: text -> a generated COCO-18 motion, drawn and played in a Shadow DOM, on any page.
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import { GenerateRequestError, type GenerateProgress, type GenerateRequest, type GenerateResult, type LoadProgress } from '../engine/api';
import { BundleChoiceError } from '../app/bundles';
import { describeError } from '../app/errors';
import { backingSize } from '../app/fit';
import { makeMotion, type Motion } from '../app/motion';
import { bundleUnits, generationProvenance } from '../app/provenance';
import { EngineError } from '../worker/client';
import {
  ATTRIBUTE_NAMES, AttributeError, PROPERTIES, attributeName, defaultOptions, formatAttribute, parseAttribute, propertyName,
  type Duration, type WidgetOptions,
} from './attributes';
import { advance, clampTime, frameAt, totalSeconds } from './clock';
import { FramePainter } from './draw';
import { exportMotion, type ExportOptions } from './exports';
import { resolveManifestUrl } from './models';
import { buildRequest, chooseGenerator, type GenerateOptions } from './request';
import { sharedEngine, type LoadedEngine } from './sharedEngine';
import { STYLES, TEMPLATE } from './styles';

declare const __MOTION_SCRIBE_VERSION__: string;

/** What generate() resolves to and the `generated` event carries: the engine's result and what was asked. */
export interface WidgetMotion extends GenerateResult {
  prompt: string;
  seconds: Duration;
}

export interface WidgetErrorDetail { type: string; message: string }

/** Where the widget's own files are: models/ and ort/ sit beside its folder (dist/widget/ -> dist/). */
const SITE_ROOT = new URL('../', import.meta.url).href;
/** Attributes whose change makes a new motion (when the element already has its engine and a prompt). */
const REGENERATE_ON = new Set<keyof WidgetOptions>(['prompt', 'seed', 'generator', 'duration', 'motionStyle']);

interface Shown {
  motion: Motion;
  result: WidgetMotion;
  request: GenerateRequest;
  spec: GeneratorSpec;
  manifest: Manifest;
}

function errorType(err: unknown): string {
  if (err instanceof EngineError) return err.detail.kind;
  if (err instanceof BundleChoiceError) return 'manifest';
  if (err instanceof GenerateRequestError) return 'request';
  if (err instanceof AttributeError) return 'attribute';
  return 'runtime';
}

export class MotionScribeElement extends HTMLElement {
  static readonly version: string = typeof __MOTION_SCRIBE_VERSION__ === 'string' ? __MOTION_SCRIBE_VERSION__ : '0.0.0-dev';
  static get observedAttributes(): string[] { return ATTRIBUTE_NAMES; }

  private readonly options: WidgetOptions = defaultOptions();
  private readonly parts: {
    frame: HTMLElement; canvas: HTMLCanvasElement; poster: HTMLImageElement; status: HTMLElement; error: HTMLElement;
    controls: HTMLElement; play: HTMLButtonElement; scrubber: HTMLInputElement; time: HTMLElement;
  };
  private engine: Promise<LoadedEngine> | null = null;
  private engineKey = '';
  private shown: Shown | null = null;
  private painter: FramePainter | null = null;
  private seconds = 0;
  private playing = false;
  private raf = 0;
  private lastTick: number | null = null;
  private generation = 0;
  private regenerateQueued = false;
  private visibility: IntersectionObserver | null = null;
  private readonly resize: ResizeObserver | null;
  private size = { width: 0, height: 0 };

  constructor() {
    super();
    const root = this.attachShadow({ mode: 'open' });
    root.innerHTML = `<style>${STYLES}</style>${TEMPLATE}`;
    const q = <T extends Element>(part: string) => root.querySelector(`[part="${part}"]`) as T;
    this.parts = {
      frame: q('frame'), canvas: q('canvas'), poster: q('poster'), status: q('status'), error: q('error'),
      controls: q('controls'), play: q('play-button'), scrubber: q('scrubber'), time: q('time'),
    };
    this.parts.play.addEventListener('click', () => (this.playing ? this.pause() : this.play()));
    this.parts.scrubber.addEventListener('input', () => {
      this.pause();
      this.currentTime = Number(this.parts.scrubber.value);
    });
    this.resize = typeof ResizeObserver === 'undefined' ? null : new ResizeObserver(() => this.measure());
    this.setStatus('Waiting to load the models');
  }

  // ---- attributes and the properties mirroring them --------------------------------------------------

  attributeChangedCallback(name: string, _old: string | null, value: string | null): void {
    const property = propertyName(name);
    if (!property) return;
    try {
      (this.options as unknown as Record<string, unknown>)[property] = parseAttribute(property, value);
    } catch (err) {
      this.fail(err);
      this.parts.error.dataset.attribute = name;
      return;
    }
    if (this.parts.error.dataset.attribute === name) this.clearError();
    switch (property) {
      case 'controls': this.parts.controls.hidden = !this.options.controls; break;
      case 'poster': this.showPoster(); break;
      case 'view': this.repaint(); break;
      case 'loading': if (this.isConnected && this.options.loading === 'eager') this.start(); break;
      case 'models':
      case 'wasmBase':
        if (this.engine) { this.engine = null; this.start(); }
        break;
      default:
        if (REGENERATE_ON.has(property)) this.queueRegenerate();
    }
  }

  // ---- lifecycle ---------------------------------------------------------------------------------------

  connectedCallback(): void {
    this.resize?.observe(this.parts.frame);
    this.measure();
    if (this.options.loading === 'eager' || typeof IntersectionObserver === 'undefined') {
      this.start();
      return;
    }
    // lazy / auto: no model bytes until the element comes near the viewport (or generate() is called).
    this.visibility = new IntersectionObserver((entries) => {
      if (entries.some((e) => e.isIntersecting)) this.start();
    }, { rootMargin: '200px' });
    this.visibility.observe(this);
  }

  disconnectedCallback(): void {
    this.visibility?.disconnect();
    this.visibility = null;
    this.resize?.disconnect();
    this.pause(); // as a media element removed from the page
  }

  /** Loads the engine (shared with the page's other elements) and, when there is a prompt, generates. */
  private start(): void {
    this.visibility?.disconnect();
    this.visibility = null;
    const first = this.engine === null;
    this.ensureEngine().catch(() => {});
    if (first && this.options.prompt.trim() !== '') this.queueRegenerate();
  }

  private ensureEngine(): Promise<LoadedEngine> {
    const key = `${this.options.models}\n${this.options.wasmBase}`;
    if (this.engine && this.engineKey === key) return this.engine;
    this.engineKey = key;
    this.setStatus('Loading the models…');
    const wasmPaths = new URL(this.options.wasmBase || 'ort/', this.options.wasmBase ? document.baseURI : SITE_ROOT).href;
    const pending = resolveManifestUrl(this.options.models, document.baseURI, new URL('models/', SITE_ROOT).href)
      .then((manifestUrl) => sharedEngine(manifestUrl, wasmPaths, (p) => this.progress('load', p)));
    this.engine = pending;
    pending.then((engine) => {
      if (this.engine !== pending) return;
      this.setStatus(this.shown ? '' : 'Ready');
      this.emit('load', { bundle: engine.manifest.id, title: engine.manifest.title, threads: engine.threads,
        generators: engine.manifest.generators.map((g) => g.id) });
    }, (err: unknown) => {
      if (this.engine !== pending) return;
      this.engine = null;
      this.fail(err, 'load');
    });
    return pending;
  }

  private queueRegenerate(): void {
    if (this.regenerateQueued || this.engine === null || this.options.prompt.trim() === '') return;
    this.regenerateQueued = true;
    queueMicrotask(() => {
      this.regenerateQueued = false;
      this.generate().catch(() => {}); // shown in the element and sent as an `error` event
    });
  }

  // ---- the API -----------------------------------------------------------------------------------------

  /** Generates a motion (options over the element's attributes), shows it and resolves to it. */
  async generate(options: GenerateOptions = {}): Promise<WidgetMotion> {
    const id = ++this.generation;
    this.visibility?.disconnect();
    const engine = await this.ensureEngine(); // a failed load is shown and announced there, once
    try {
      const request = buildRequest(options, this.options, engine.manifest.generators);
      this.setStatus('Generating…');
      this.clearError();
      const result = await engine.client.generate(request, (p) => this.progress('generate', p));
      const motion: WidgetMotion = { ...result, prompt: request.text, seconds: request.seconds };
      // A later generate() supersedes this one: its motion is still returned, but neither shown nor announced.
      if (id === this.generation) {
        const spec = chooseGenerator(engine.manifest.generators, request.generator!);
        this.show({ motion: makeMotion(result.frames, result.fps, engine.manifest.motion.normalisation.y_axis), result: motion, request, spec, manifest: engine.manifest });
        this.emit('generated', { prompt: motion.prompt, seed: motion.seed, generator: motion.generator, seconds: motion.seconds,
          frameCount: motion.frameCount, fps: motion.fps, timings: motion.timings });
      }
      return motion;
    } catch (err) {
      if (id === this.generation) this.fail(err, 'generate');
      throw err;
    }
  }

  play(): void {
    if (!this.shown || this.playing) return;
    if (!this.options.loop && this.seconds >= this.totalTime) this.seconds = 0;
    this.playing = true;
    this.lastTick = null;
    this.raf = requestAnimationFrame((t) => this.tick(t));
    this.updateControls();
    this.emit('play', { currentTime: this.seconds });
  }

  pause(): void {
    if (!this.playing) return;
    this.stopClock();
    this.updateControls();
    this.emit('pause', { currentTime: this.seconds, ended: !this.options.loop && this.seconds >= this.totalTime });
  }

  get paused(): boolean { return !this.playing; }
  get loaded(): boolean { return this.shown !== null; }
  /** The motion on show (null before the first one). */
  get motion(): WidgetMotion | null { return this.shown?.result ?? null; }
  /** The motion's length in seconds (0 before the first one). */
  get totalTime(): number { return this.shown ? totalSeconds(this.shown.motion.frameCount, this.shown.motion.fps) : 0; }

  get currentTime(): number { return this.seconds; }
  set currentTime(value: number) {
    this.seconds = clampTime(Number(value), this.totalTime);
    this.repaint();
  }

  /** A download of the motion on show, in one of the app's export formats (exports.ts). */
  async export(format: string, options: ExportOptions = {}): Promise<File> {
    const shown = this.shown;
    try {
      if (!shown) throw new Error('export: there is no motion yet; generate one first');
      const { manifest, request, result, spec } = shown;
      return await exportMotion({
        motion: shown.motion, seed: result.seed, caption: result.prompt,
        provenance: generationProvenance(request, result, spec, manifest), units: bundleUnits(manifest),
      }, format, options);
    } catch (err) {
      this.emit('error', { type: 'export', message: (err as Error).message });
      throw err;
    }
  }

  // ---- drawing and the clock -----------------------------------------------------------------------

  private show(shown: Shown): void {
    this.shown = shown;
    this.seconds = 0;
    this.painter = null;
    this.parts.poster.hidden = true;
    this.setStatus('');
    this.parts.play.disabled = false;
    this.parts.scrubber.disabled = false;
    this.parts.scrubber.max = String(this.totalTime);
    this.repaint();
    if (this.options.autoplay) {
      this.stopClock();
      this.play();
    } else {
      this.updateControls();
    }
  }

  private measure(): void {
    this.parts.frame.classList.toggle('inline-host', this.isConnected && getComputedStyle(this).display === 'inline');
    const dpr = typeof devicePixelRatio === 'number' ? devicePixelRatio : 1;
    const width = backingSize(this.parts.frame.clientWidth || 300, dpr);
    const height = backingSize(this.parts.frame.clientHeight || 300, dpr);
    if (width === this.size.width && height === this.size.height) return;
    this.size = { width, height };
    this.painter = null;
    this.repaint();
  }

  private repaint(): void {
    const shown = this.shown;
    if (!shown) return;
    if (!this.painter || this.painter.view !== this.options.view) {
      this.painter = new FramePainter(this.parts.canvas, shown.motion, this.options.view, this.size.width || 300, this.size.height || 300);
    }
    this.painter.draw(frameAt(this.seconds, shown.motion.fps, shown.motion.frameCount));
    this.parts.canvas.dataset.view = this.options.view;
    this.updateControls();
  }

  private tick(time: number): void {
    if (!this.playing) return;
    const elapsed = this.lastTick === null ? 0 : (time - this.lastTick) / 1000;
    this.lastTick = time;
    const next = advance(this.seconds, elapsed, this.options.timeScale, this.totalTime, this.options.loop);
    this.seconds = next.seconds;
    this.repaint();
    if (next.ended) this.pause();
    else this.raf = requestAnimationFrame((t) => this.tick(t));
  }

  private stopClock(): void {
    cancelAnimationFrame(this.raf);
    this.playing = false;
    this.lastTick = null;
  }

  private updateControls(): void {
    this.parts.play.textContent = this.playing ? '\u275A\u275A' : '\u25B6';
    this.parts.play.setAttribute('aria-label', this.playing ? 'Pause' : 'Play');
    this.parts.scrubber.value = String(this.seconds);
    this.parts.time.textContent = `${this.seconds.toFixed(1)} / ${this.totalTime.toFixed(1)} s`;
  }

  // ---- status, errors, events ------------------------------------------------------------------------

  private showPoster(): void {
    const { poster } = this.parts;
    if (this.options.poster) poster.src = new URL(this.options.poster, document.baseURI).href;
    else poster.removeAttribute('src');
    poster.hidden = !this.options.poster || this.shown !== null;
  }

  private progress(phase: 'load' | 'generate', p: LoadProgress | GenerateProgress): void {
    const file = 'file' in p && p.file ? ` ${p.file}` : '';
    if (!this.shown) this.setStatus(phase === 'load' ? `Loading the models…${file}` : `Generating… ${p.stage} ${p.done}/${p.total}`);
    this.emit('progress', { phase, ...p });
  }

  private setStatus(text: string): void {
    this.parts.status.textContent = text;
    this.parts.status.hidden = text === '';
  }

  private clearError(): void {
    this.parts.error.hidden = true;
    this.parts.error.textContent = '';
    delete this.parts.error.dataset.type;
    delete this.parts.error.dataset.attribute;
  }

  private fail(err: unknown, during: 'load' | 'generate' = 'generate'): void {
    const detail: WidgetErrorDetail = {
      type: errorType(err),
      message: err instanceof AttributeError ? err.message : describeError(err, during),
    };
    this.setStatus('');
    this.parts.error.textContent = detail.message;
    this.parts.error.hidden = false;
    this.parts.error.dataset.type = detail.type;
    delete this.parts.error.dataset.attribute;
    this.emit('error', detail);
  }

  // As media elements' and <model-viewer>'s events, they do not bubble: an `error` reaching window would look
  // like a script error to the page's error monitoring.
  private emit(type: string, detail: unknown): void {
    this.dispatchEvent(new CustomEvent(type, { detail }));
  }
}

// Each attribute's property: reading gives the parsed value, writing sets (or, for null / false, removes) the attribute.
for (const property of PROPERTIES) {
  Object.defineProperty(MotionScribeElement.prototype, property, {
    configurable: true,
    enumerable: true,
    get(this: MotionScribeElement) { return (this as unknown as { options: WidgetOptions }).options[property]; },
    set(this: MotionScribeElement, value: unknown) {
      const text = formatAttribute(property, value as never);
      if (text === null) this.removeAttribute(attributeName(property));
      else this.setAttribute(attributeName(property), text);
    },
  });
}

// The properties above, typed (declaration merging with the class).
// eslint-disable-next-line @typescript-eslint/no-empty-object-type
export interface MotionScribeElement extends WidgetOptions {}
