// Several export files as one download (fflate; stored entries would do, but JSON deflates ~10x).
import { strToU8, zipSync, type Zippable } from 'fflate';
import type { NamedFile } from './keypoints';

export function zipFiles(files: NamedFile[]): Uint8Array {
  const entries: Zippable = {};
  for (const f of files) {
    if (f.name in entries) throw new Error(`Two export files are both named ${f.name}`);
    entries[f.name] = strToU8(f.text);
  }
  return zipSync(entries, { level: 6 });
}
