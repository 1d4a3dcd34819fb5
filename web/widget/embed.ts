// The iframe embed (embed.html): one <motion-scribe> filling the frame, its attributes from the URL query,
// and the same API over postMessage for the parent page, restricted to the origins `allow-origins` lists.
import { ATTRIBUTE_NAMES } from './attributes';
import { EMBED_TAG, acceptsMessage, parseAllowOrigins, parseRequest, type EmbedEvent, type EmbedReply, type EmbedRequest } from './embedProtocol';
import type { MotionScribeElement } from './element';
import './index';

const EVENTS = ['load', 'progress', 'generated', 'play', 'pause', 'error'];

function stateOf(el: MotionScribeElement) {
  return { currentTime: el.currentTime, totalTime: el.totalTime, paused: el.paused, timeScale: el.timeScale, loaded: el.loaded };
}

async function call(el: MotionScribeElement, request: EmbedRequest): Promise<unknown> {
  const [first, second] = request.args;
  switch (request.method) {
    case 'generate': return el.generate((first ?? {}) as Parameters<MotionScribeElement['generate']>[0]);
    case 'play': el.play(); return stateOf(el);
    case 'pause': el.pause(); return stateOf(el);
    case 'getState': return stateOf(el);
    case 'setCurrentTime': el.currentTime = Number(first); return stateOf(el);
    case 'setTimeScale': el.timeScale = Number(first); return stateOf(el);
    case 'export': {
      const { onProgress: _dropped, ...options } = (second ?? {}) as Parameters<MotionScribeElement['export']>[1] & object;
      return el.export(String(first), options);
    }
  }
}

export function startEmbed(win: Window = window): MotionScribeElement {
  const search = new URLSearchParams(win.location.search);
  const el = win.document.createElement('motion-scribe');
  for (const name of ATTRIBUTE_NAMES) {
    const value = search.get(name);
    if (value !== null) el.setAttribute(name, value);
  }
  win.document.body.append(el);

  const { origins, problems } = parseAllowOrigins(search.get('allow-origins'));
  for (const problem of problems) console.warn(`motion-scribe embed: ${problem}`);
  const parent = win.parent !== win ? win.parent : null;
  // Events go to each allowed origin by name: the browser delivers only the one the parent really has.
  const tell = (message: EmbedEvent | EmbedReply, origin?: string) => {
    if (!parent) return;
    for (const target of origin ? [origin] : origins) parent.postMessage(message, target);
  };
  for (const event of EVENTS) {
    el.addEventListener(event, (e) => tell({ source: EMBED_TAG, event, detail: (e as CustomEvent).detail }));
  }
  win.addEventListener('message', (event: MessageEvent) => {
    if (!acceptsMessage(event, origins, parent)) return;
    const request = parseRequest(event.data);
    if (!request) return;
    call(el, request).then(
      (result) => tell({ source: EMBED_TAG, id: request.id, result }, event.origin),
      (err: unknown) => tell({ source: EMBED_TAG, id: request.id, error: { type: (err as { detail?: { kind?: string } }).detail?.kind ?? 'request', message: (err as Error)?.message ?? String(err) } }, event.origin),
    );
  });
  tell({ source: EMBED_TAG, event: 'ready', detail: { version: (el.constructor as typeof MotionScribeElement).version } });
  return el;
}

startEmbed();
