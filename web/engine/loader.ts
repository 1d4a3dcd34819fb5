// Where bundle files come from: `fetch` on our origin in the browser, the file system in Node tests; and where
// checked copies are kept for the next visit (a FileCache: the Cache API in the browser).
// Locations are absolute URLs (browser) or absolute paths (Node); `resolve` joins them like a URL would.

export interface Loader {
  /** Absolute location of `relative` next to `base` (a file location, like a manifest's). */
  resolve(base: string, relative: string): string;
  /** The folder holding `location`, with a trailing separator. */
  folderOf(location: string): string;
  read(location: string): Promise<Uint8Array>;
  readText(location: string): Promise<string>;
  /** Size in bytes, or null when the file does not exist: asked only after a read failed, to tell "missing" apart. */
  size(location: string): Promise<number | null>;
}

export class LoadError extends Error {
  /**
   * `status`: the HTTP status the server answered with; unset when no answer came (offline, or the file system).
   * `missing`: the file is not there (404, or a dev server's HTML page for an unknown path).
   */
  constructor(message: string, readonly location: string, readonly status?: number, readonly missing = false) {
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
    if (!response.ok) {
      throw new LoadError(`Could not fetch ${location}: HTTP ${response.status}`, location, response.status, response.status === 404);
    }
    // Dev servers sometimes answer unknown paths with index.html (SPA fallback): that is a missing file.
    if ((response.headers.get('content-type') ?? '').startsWith('text/html') && !location.endsWith('.html')) {
      throw new LoadError(`Could not fetch ${location}: the server answered with a web page, not the file`, location, response.status, true);
    }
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
      if (!response.ok) throw new LoadError(`Could not check ${location}: HTTP ${response.status}`, location, response.status);
      const type = response.headers.get('content-type') ?? '';
      if (type.startsWith('text/html') && !location.endsWith('.html')) return null;
      const length = response.headers.get('content-length');
      return length === null ? 0 : Number(length);
    },
  };
}

/** A file's bytes as kept, with the sha256 they had when they were checked and stored. */
export interface CachedFile { bytes: Uint8Array; sha256: string }

/**
 * Checked copies of bundle files, kept between visits. One entry per location: storing a file again (a new
 * sha256 in the manifest) replaces the old copy, so the cache holds each file once.
 */
export interface FileCache {
  get(location: string): Promise<CachedFile | null>;
  put(location: string, file: CachedFile): Promise<void>;
}

/** The Cache Storage entry the bundle files are kept in (also what the service worker leaves alone: vite.config.ts). */
export const BUNDLE_CACHE_NAME = 'motionscribe-bundle-files';
const SHA_HEADER = 'x-motionscribe-sha256';

/** A FileCache in the browser's Cache Storage, or null where there is none (Node, an insecure origin). */
export function cacheStorageFileCache(name = BUNDLE_CACHE_NAME): FileCache | null {
  const storage = (globalThis as { caches?: CacheStorage }).caches;
  if (!storage) return null;
  let opened: Promise<Cache> | null = null;
  const open = () => (opened ??= storage.open(name));
  return {
    async get(location) {
      const response = await (await open()).match(location);
      const sha256 = response?.headers.get(SHA_HEADER);
      if (!response || !sha256) return null;
      return { bytes: new Uint8Array(await response.arrayBuffer()), sha256 };
    },
    async put(location, file) {
      const headers = { [SHA_HEADER]: file.sha256, 'content-length': String(file.bytes.length) };
      await (await open()).put(location, new Response(file.bytes as Uint8Array<ArrayBuffer>, { headers }));
    },
  };
}

/** A FileCache in memory (tests, and a page that should keep nothing). */
export function memoryFileCache(): FileCache & { entries: Map<string, CachedFile> } {
  const entries = new Map<string, CachedFile>();
  return {
    entries,
    get: async (location) => entries.get(location) ?? null,
    put: async (location, file) => { entries.set(location, { bytes: file.bytes.slice(), sha256: file.sha256 }); },
  };
}
