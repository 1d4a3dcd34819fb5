// A Loader over the file system, for running the engine in Node against public/models/.
import { readFile, stat } from 'node:fs/promises';
import path from 'node:path';
import { LoadError, type Loader } from '../../web/engine/loader';

export function fileLoader(): Loader {
  return {
    resolve: (base, relative) => path.resolve(path.dirname(base), relative),
    folderOf: (location) => path.dirname(location) + path.sep,
    async read(location) {
      try {
        return new Uint8Array(await readFile(location));
      } catch (err) {
        throw new LoadError(`Could not read ${location}: ${(err as Error).message}`, location);
      }
    },
    async readText(location) {
      return new TextDecoder().decode(await this.read(location));
    },
    async size(location) {
      try {
        return (await stat(location)).size;
      } catch {
        return null;
      }
    },
  };
}
