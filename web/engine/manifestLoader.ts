// Reading a bundle's manifest through a Loader: fetch it, parse and validate it (contracts/manifest.ts),
// and check that every file it names is there with the declared size.
import { bundleFiles, ManifestError, parseManifest, type Manifest } from '../contracts/manifest';
import type { Loader } from './loader';

/** Checks that each file named by the manifest exists next to it with the declared size. */
export async function checkBundleFiles(m: Manifest, manifestLocation: string, loader: Loader): Promise<void> {
  const results = await Promise.all(bundleFiles(m).map(async (f) => {
    const location = loader.resolve(manifestLocation, f.file);
    const size = await loader.size(location);
    if (size === null) return `${f.role} file "${f.file}" is missing (looked for ${location})`;
    if (f.bytes !== undefined && size !== f.bytes) {
      return `${f.role} file "${f.file}" is ${size} bytes, the manifest says ${f.bytes}`;
    }
    return null;
  }));
  const problems = results.filter((p): p is string => p !== null);
  if (problems.length) throw new ManifestError(manifestLocation, problems);
}

/** Reads, parses, validates and file-checks a manifest. */
export async function loadManifest(manifestLocation: string, loader: Loader): Promise<Manifest> {
  const manifest = parseManifest(await loader.readText(manifestLocation), manifestLocation);
  await checkBundleFiles(manifest, manifestLocation, loader);
  return manifest;
}
