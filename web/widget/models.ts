// Where the element's models come from: a bundle id of the models index beside the widget (as the app's
// ?models=), or the URL of any bundle's manifest.json, so a site can host the models itself.
import { BundleChoiceError, chooseBundle, parseBundleIndex } from '../app/bundles';

/** A `models` value is a manifest URL when it ends in .json or looks like a URL or path; else a bundle id. */
export function isManifestUrl(models: string): boolean {
  return /\.json(\?.*)?$/i.test(models) || /^([a-z][a-z0-9+.-]*:|\.{0,2}\/)/i.test(models);
}

/** The manifest's absolute URL: `models` resolved against the page, or looked up in `<modelsRoot>index.json`. */
export async function resolveManifestUrl(models: string, documentBase: string, modelsRoot: string, fetchImpl: typeof fetch = fetch): Promise<string> {
  if (isManifestUrl(models)) return new URL(models, documentBase).href;
  const where = new URL('index.json', modelsRoot).href;
  const response = await fetchImpl(where).catch((err: Error) => {
    throw new BundleChoiceError(`Could not fetch ${where}: ${err.message}`);
  });
  if (!response.ok) throw new BundleChoiceError(`Could not fetch ${where}: HTTP ${response.status}`);
  const index = parseBundleIndex(await response.json().catch(() => null), where);
  return chooseBundle(index, models === '' ? null : models, modelsRoot).manifestUrl;
}
