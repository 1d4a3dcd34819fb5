// Where bundle files come from: `fetch` on our origin in the browser, the file system in Node tests.
// Locations are absolute URLs (browser) or absolute paths (Node); `resolve` joins them like a URL would.

export interface Loader {
  /** Absolute location of `relative` next to `base` (a file location, like a manifest's). */
  resolve(base: string, relative: string): string;
  /** The folder holding `location`, with a trailing separator. */
  folderOf(location: string): string;
  read(location: string): Promise<Uint8Array>;
  readText(location: string): Promise<string>;
  /** Size in bytes, or null when the file does not exist. */
  size(location: string): Promise<number | null>;
}

export class LoadError extends Error {
  constructor(message: string, readonly location: string) {
    super(message);
    this.name = 'LoadError';
  }
}

/** Lowercase hex sha256 of `bytes` (Web Crypto: the page, the worker and Node all have it). */
export async function sha256Hex(bytes: Uint8Array): Promise<string> {
  const digest = await crypto.subtle.digest('SHA-256', bytes as Uint8Array<ArrayBuffer>);
  return Array.from(new Uint8Array(digest), (b) => b.toString(16).padStart(2, '0')).join('');
}

export function fetchLoader(fetchImpl: typeof fetch = (...args) => fetch(...args)): Loader {
  async function get(location: string): Promise<Response> {
    let response: Response;
    try {
      response = await fetchImpl(location);
    } catch (err) {
      throw new LoadError(`Could not fetch ${location}: ${(err as Error).message}`, location);
    }
    if (!response.ok) throw new LoadError(`Could not fetch ${location}: HTTP ${response.status}`, location);
    return response;
  }
  return {
    resolve: (base, relative) => new URL(relative, base).href,
    folderOf: (location) => new URL('./', location).href,
    read: async (location) => new Uint8Array(await (await get(location)).arrayBuffer()),
    readText: async (location) => (await get(location)).text(),
    async size(location) {
      let response: Response;
      try {
        response = await fetchImpl(location, { method: 'HEAD' });
      } catch (err) {
        throw new LoadError(`Could not reach ${location}: ${(err as Error).message}`, location);
      }
      if (response.status === 404) return null;
      if (!response.ok) throw new LoadError(`Could not check ${location}: HTTP ${response.status}`, location);
      // Dev servers sometimes answer unknown paths with index.html (SPA fallback): treat HTML as missing.
      const type = response.headers.get('content-type') ?? '';
      if (type.startsWith('text/html') && !location.endsWith('.html')) return null;
      const length = response.headers.get('content-length');
      if (length !== null) return Number(length);
      const body = await fetchImpl(location);
      return body.ok ? (await body.arrayBuffer()).byteLength : null;
    },
  };
}
