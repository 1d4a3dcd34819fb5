// Reading a bundle through a Loader: its manifest (fetched, parsed and validated: contracts/manifest.ts), then
// each file it names when that file is first needed, checked against the size and sha256 the manifest gives it.
// No request goes out per file up front: the manifest's sizes and sums stand in for the HEAD checks this once did.
// With a FileCache, checked files are kept for the next visit and read from there while their sha256 still
// matches the manifest's, and the manifest itself is read from there when the network cannot be reached.
import { bundleFiles, ManifestError, parseManifest, type BundleFile, type Manifest, type OnnxFile } from '../contracts/manifest';
import { LoadError, sha256Hex, type FileCache, type Loader } from './loader';
import { timed } from './phases';

/** What is wrong with a file of `size` bytes and sha256 `digest` (null: not computed) against its entry, or null. */
export function fileProblem(f: BundleFile, size: number, digest: string | null): string | null {
  if (f.bytes !== undefined && size !== f.bytes) {
    const how = size < f.bytes ? 'truncated, or from another bundle version' : 'from another bundle version';
    return `${f.role} file "${f.file}" is ${size} bytes, the manifest says ${f.bytes} (${how})`;
  }
  if (f.sha256 !== undefined && digest !== null && digest !== f.sha256) {
    return `${f.role} file "${f.file}" has sha256 ${digest}, the manifest says ${f.sha256}: the file is damaged or from another bundle version`;
  }
  return null;
}

/**
 * A file the manifest names, with what it should be. `graphSha256`: an ONNX graph's sum, which createSession checks
 * as the graph loads (engine/session.ts), so it is not hashed twice; the caller keeps the graph once it loaded.
 */
interface Entry extends BundleFile { graphSha256?: string }

function entries(m: Manifest): Entry[] {
  const graphs: OnnxFile[] = [m.text_encoder.onnx, ...m.tokenizers.flatMap((t) => [t.encoder, t.decoder]),
    ...m.generators.flatMap((g) => [g.onnx, g.text_onnx, g.length_estimator].filter((f): f is OnnxFile => f !== undefined))];
  return bundleFiles(m).map((f) => (f.sha256 ? f : { ...f, graphSha256: graphs.find((g) => g.file === f.file)?.sha256 }));
}

/** The bundle's files as the engine reads them: each checked against its manifest entry on first use. */
export class BundleReader {
  private readonly entries: Map<string, Entry>;
  /** Bytes `read` answered from the cache, kept there under the manifest's sha256: not hashed nor stored again. */
  private readonly cached = new WeakSet<Uint8Array>();

  constructor(readonly manifest: Manifest, readonly manifestLocation: string, private readonly loader: Loader,
    private readonly cache: FileCache | null = null) {
    this.entries = new Map(entries(manifest).map((f) => [loader.resolve(manifestLocation, f.file), f]));
  }

  location(file: string): string {
    return this.loader.resolve(this.manifestLocation, file);
  }

  /**
   * The bytes of `file` (a path the manifest names, relative to it), checked against its entry: present, of the
   * declared size (where the manifest gives one; older bundles' tokenizer files have none) and sha256 (an ONNX
   * graph's when it loads: `keep` it then). A file the manifest does not name is read as it is. From the cache
   * when it holds the file with the manifest's sha256.
   */
  async read(file: string): Promise<Uint8Array> {
    const location = this.location(file);
    const entry = this.entries.get(location);
    if (!entry) return this.loader.read(location);
    const sha256 = entry.sha256 ?? entry.graphSha256;
    const cache = this.cache;
    const kept = sha256 && cache ? await timed(`cache ${file}`, () => cache.get(location)).catch(() => null) : null;
    if (kept && kept.sha256 === sha256 && fileProblem(entry, kept.bytes.length, null) === null) {
      this.cached.add(kept.bytes);
      return kept.bytes;
    }
    let bytes: Uint8Array;
    try {
      bytes = await timed(`fetch ${file}`, () => this.loader.read(location));
    } catch (err) {
      // Only now, with a read failed, ask whether the file is there at all: so the message can say "missing".
      const missing = err instanceof LoadError && (err.missing || (err.status === undefined && await this.loader.size(location).catch(() => 0) === null));
      if (missing) throw new ManifestError(this.manifestLocation, [`${entry.role} file "${entry.file}" is missing (looked for ${location})`]);
      throw err;
    }
    const problem = fileProblem(entry, bytes.length, entry.sha256 ? await timed(`sha256 ${file}`, () => sha256Hex(bytes)) : null);
    if (problem) throw new ManifestError(this.manifestLocation, [problem]);
    if (entry.sha256) this.store(location, bytes, entry.sha256);
    return bytes;
  }

  /** Whether `bytes` (from `read`) came from the cache, stored there with the sha256 the manifest gives them. */
  fromCache(bytes: Uint8Array): boolean {
    return this.cached.has(bytes);
  }

  /** Keeps an ONNX graph that loaded (so its sha256 matched the manifest's) for the next visit, unless it came from there. */
  keep(file: string, bytes: Uint8Array): void {
    if (this.cached.has(bytes)) return;
    const location = this.location(file);
    const sha256 = this.entries.get(location)?.graphSha256;
    if (sha256) this.store(location, bytes, sha256);
  }

  /** Written in the background: a full or blocked cache costs the next visit a download, not this one its file or time. */
  private store(location: string, bytes: Uint8Array, sha256: string): void {
    this.cache?.put(location, { bytes, sha256 }).catch(() => {});
  }

  /** A Loader whose reads go through `read` (for code that takes a Loader, like engine/understanding.ts). */
  asLoader(): Loader {
    return { ...this.loader, read: (location) => this.read(location), readText: async (location) => new TextDecoder().decode(await this.read(location)) };
  }
}

/**
 * The manifest's text: from the network, kept in `cache` for a visit without one; from `cache` only when no answer
 * came at all (offline). A server that answers with an error is believed.
 */
async function readManifestText(location: string, loader: Loader, cache: FileCache | null): Promise<string> {
  try {
    const bytes = await loader.read(location);
    if (cache) sha256Hex(bytes).then((sha256) => cache.put(location, { bytes, sha256 })).catch(() => {});
    return new TextDecoder().decode(bytes);
  } catch (err) {
    const kept = cache && err instanceof LoadError && err.status === undefined ? await cache.get(location).catch(() => null) : null;
    if (!kept) throw err;
    return new TextDecoder().decode(kept.bytes);
  }
}

/** Reads, parses and validates a manifest; its files are checked as they are read (BundleReader). */
export async function loadManifest(manifestLocation: string, loader: Loader, cache: FileCache | null = null): Promise<Manifest> {
  return timed('manifest', async () => parseManifest(await readManifestText(manifestLocation, loader, cache), manifestLocation));
}

/**
 * Checks every file the manifest names at once, reading each whole (sizes and the tokenizer's and understanding
 * files' sums; ONNX graphs' sums are checked as they load): for tools and tests that want a whole bundle checked
 * (the app reads each file on first use instead).
 */
export async function checkBundleFiles(m: Manifest, manifestLocation: string, loader: Loader): Promise<void> {
  const reader = new BundleReader(m, manifestLocation, loader);
  const results = await Promise.all(bundleFiles(m).map((f) => reader.read(f.file).then(() => null, (err: unknown) => {
    if (err instanceof ManifestError) return err.problems;
    throw err;
  })));
  const problems = results.flatMap((p) => p ?? []);
  if (problems.length) throw new ManifestError(manifestLocation, problems);
}
