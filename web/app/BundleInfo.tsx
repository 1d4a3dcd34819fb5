// What the loaded bundle is: title, a warning for random-weight fixtures, and its data licence.
import type { Manifest } from '../contracts/manifest';
import type { Loaded } from '../worker/client';

export function BundleInfo({ manifest, runtime }: { manifest: Manifest; runtime: Pick<Loaded, 'threads' | 'executionProvider' | 'note'> }) {
  const p = manifest.provenance;
  const { threads, executionProvider, note } = runtime;
  const where = executionProvider === 'webgpu' ? 'WebGPU' : `${threads} thread${threads === 1 ? '' : 's'}`;
  return (
    <section className="bundle-info" aria-label="Model bundle">
      <div>
        <strong>{manifest.title}</strong> <span className="muted" data-testid="runtime">({manifest.id}, {manifest.motion.fps} fps, {where})</span>
      </div>
      {executionProvider === 'webgpu' && (
        <p className="fixture-note" role="note" data-testid="webgpu-note">
          Running on WebGPU: its sums differ slightly from WebAssembly's, so a link's seed may give another motion here.
        </p>
      )}
      {note && <p className="fixture-note" role="note" data-testid="runtime-note">{note}</p>}
      {manifest.fixture && (
        <p className="fixture-note" role="note" data-testid="fixture-note">
          Test fixture: this bundle has random weights, so its motions are noise, not the text.
        </p>
      )}
      <p className="licence" data-testid="licence">
        Data: {p.data}. Licence: {p.licence}
        {p.commercial_use ? '.' : ' — non-commercial use only.'}
      </p>
    </section>
  );
}
