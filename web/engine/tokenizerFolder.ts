// Where a bundle's text tokenizer folder is, as transformers.js wants it: a root folder plus one plain folder
// name. transformers.js only joins a model id onto `env.localModelPath` when the id looks like a hub id, so
// `../minilm` (a sibling bundle's folder, shared instead of copied) or `.` must be resolved here first.

export interface TokenizerFolder {
  /** Folder holding the tokenizer folder, with a trailing separator (URL or file path, like the bundle's). */
  root: string;
  /** The tokenizer folder's own name. */
  name: string;
}

const isUrl = (location: string) => /^[a-z][a-z0-9+.-]*:\/\//i.test(location);
const encodePath = (p: string) => p.split('/').map(encodeURIComponent).join('/');

/** Resolves `tokenizerDir` (relative to `bundleFolder`, which ends in a separator) to its root and name. */
export function tokenizerFolder(bundleFolder: string, tokenizerDir: string): TokenizerFolder {
  if (tokenizerDir.startsWith('/') || isUrl(tokenizerDir)) {
    throw new Error(`text_encoder.tokenizer_dir must be relative to the bundle folder, got "${tokenizerDir}"`);
  }
  const url = isUrl(bundleFolder);
  const base = url ? new URL(bundleFolder) : new URL(`file://${encodePath(bundleFolder.replaceAll('\\', '/'))}`);
  const folder = new URL(`${encodePath(tokenizerDir.replace(/\/+$/, '') || '.')}/`, base);
  const root = new URL('../', folder);
  const name = decodeURIComponent(folder.pathname.slice(root.pathname.length).replace(/\/$/, ''));
  if (name === '') throw new Error(`text_encoder.tokenizer_dir "${tokenizerDir}" resolves to the site root`);
  return { root: url ? root.href : decodeURIComponent(root.pathname), name };
}
