// Reading a bundle's manifest through a Loader: fetch it, parse and validate it (contracts/manifest.ts),
// and check that every file it names is there with the declared size (and sha256, for files other than ONNX
// graphs, whose sums are checked as each graph loads: engine/session.ts).
import { bundleFiles, ManifestError, parseManifest, type Manifest } from '../contracts/manifest';
import { sha256Hex, type Loader } from './loader';

/** Checks that each file named by the manifest exists next to it with the declared size and sha256. */
export async function checkBundleFiles(m: Manifest, manifestLocation: string, loader: Loader): Promise<void> {
  const results = await Promise.all(bundleFiles(m).map(async (f) => {
    const location = loader.resolve(manifestLocation, f.file);
    const size = await loader.size(location);
    if (size === null) return `${f.role} file "${f.file}" is missing (looked for ${location})`;
    if (f.bytes !== undefined && size !== f.bytes) {
      const how = size < f.bytes ? 'truncated, or from another bundle version' : 'from another bundle version';
      return `${f.role} file "${f.file}" is ${size} bytes, the manifest says ${f.bytes} (${how})`;
    }
    if (f.sha256 !== undefined) {
      const digest = await sha256Hex(await loader.read(location));
      if (digest !== f.sha256) {
        return `${f.role} file "${f.file}" has sha256 ${digest}, the manifest says ${f.sha256}: the file is damaged or from another bundle version`;
      }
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
