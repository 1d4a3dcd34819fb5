// The iframe embed's postMessage protocol: which messages it acts on and what they look like. The embed
// acts only on messages from its parent window whose origin the embedding page listed in `allow-origins`,
// and answers that origin by name (never '*').

export const EMBED_TAG = 'motion-scribe';

export const EMBED_METHODS = ['generate', 'play', 'pause', 'getState', 'setCurrentTime', 'setTimeScale', 'export'] as const;
export type EmbedMethod = (typeof EMBED_METHODS)[number];

/** Parent -> embed: call `method` with `args`; answered by an EmbedReply with the same id. */
export interface EmbedRequest { source: typeof EMBED_TAG; id: number | string; method: EmbedMethod; args: unknown[] }
/** Embed -> parent. */
export type EmbedReply =
  | { source: typeof EMBED_TAG; id: number | string; result: unknown }
  | { source: typeof EMBED_TAG; id: number | string; error: { type: string; message: string } };
/** Embed -> parent: the element's events (load, progress, generated, play, pause, error) and `ready` once. */
export interface EmbedEvent { source: typeof EMBED_TAG; event: string; detail: unknown }

/** `allow-origins`: origins separated by spaces or commas, each scheme://host[:port] exactly; '*' is refused. */
export function parseAllowOrigins(raw: string | null): { origins: string[]; problems: string[] } {
  const origins: string[] = [];
  const problems: string[] = [];
  for (const item of (raw ?? '').split(/[\s,]+/).filter(Boolean)) {
    if (item === '*') {
      problems.push('allow-origins: "*" is not accepted; list each origin that may control this embed');
      continue;
    }
    let url: URL | null = null;
    try {
      url = new URL(item);
    } catch {
      url = null;
    }
    const origin = url && /^https?:$/.test(url.protocol) ? url.origin : null;
    if (!origin || origin !== item.replace(/\/$/, '')) {
      problems.push(`allow-origins: "${item}" is not an origin (scheme://host[:port], no path)`);
      continue;
    }
    if (!origins.includes(origin)) origins.push(origin);
  }
  if (origins.length === 0 && problems.length === 0) {
    problems.push('allow-origins is empty: no page may control this embed (add allow-origins=<the embedding page\'s origin> to its URL)');
  }
  return { origins, problems };
}

/** Whether the embed should act on a message: from its parent window, from an allowed origin. */
export function acceptsMessage(event: { origin: string; source: unknown }, allowed: readonly string[], parent: unknown): boolean {
  return event.source !== null && event.source === parent && allowed.includes(event.origin);
}

/** The request a message holds, or null for anything else (other scripts' messages share the channel). */
export function parseRequest(data: unknown): EmbedRequest | null {
  if (typeof data !== 'object' || data === null) return null;
  const d = data as Partial<EmbedRequest>;
  if (d.source !== EMBED_TAG || !EMBED_METHODS.includes(d.method as EmbedMethod)) return null;
  if (!(typeof d.id === 'number' || typeof d.id === 'string')) return null;
  return { source: EMBED_TAG, id: d.id, method: d.method as EmbedMethod, args: Array.isArray(d.args) ? d.args : [] };
}
