// Which model bundle to load: `?models=<id>` picks from public/models/index.json, else its "default".

export interface BundleEntry { id: string; path: string; title: string }
export interface BundleIndex { default: string; bundles: BundleEntry[] }

export class BundleChoiceError extends Error {
  constructor(message: string) {
    super(message);
    this.name = 'BundleChoiceError';
  }
}

export function modelsRoot(): string {
  return new URL(`${import.meta.env.BASE_URL}models/`, window.location.origin).href;
}

export function parseBundleIndex(json: unknown, where: string): BundleIndex {
  const index = json as Partial<BundleIndex>;
  if (typeof index?.default !== 'string' || !Array.isArray(index.bundles)) {
    throw new BundleChoiceError(`${where} must hold {"default": "<id>", "bundles": [{"id", "path", "title"}]}`);
  }
  index.bundles.forEach((b, i) => {
    if (typeof b?.id !== 'string' || typeof b.path !== 'string' || typeof b.title !== 'string') {
      throw new BundleChoiceError(`${where}: bundles[${i}] needs string "id", "path" and "title"`);
    }
  });
  return index as BundleIndex;
}

/** The entry for `requested` (or the default), with its manifest's absolute URL. */
export function chooseBundle(index: BundleIndex, requested: string | null, root: string): BundleEntry & { manifestUrl: string } {
  const id = requested ?? index.default;
  const entry = index.bundles.find((b) => b.id === id);
  if (!entry) {
    const known = index.bundles.map((b) => `"${b.id}"`).join(', ') || 'none';
    throw new BundleChoiceError(`There is no model bundle "${id}" in models/index.json (available: ${known}).`);
  }
  return { ...entry, manifestUrl: new URL(entry.path, root).href };
}

export async function resolveBundle(search: string): Promise<BundleEntry & { manifestUrl: string }> {
  const root = modelsRoot();
  const where = `${root}index.json`;
  const response = await fetch(where).catch((err: Error) => {
    throw new BundleChoiceError(`Could not fetch ${where}: ${err.message}`);
  });
  if (!response.ok) throw new BundleChoiceError(`Could not fetch ${where}: HTTP ${response.status}`);
  const index = parseBundleIndex(await response.json().catch(() => null), where);
  return chooseBundle(index, new URLSearchParams(search).get('models'), root);
}
