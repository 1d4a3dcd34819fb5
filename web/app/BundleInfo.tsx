// What the loaded bundle is: title, a warning for random-weight fixtures, and its data licence.
import type { Manifest } from '../contracts/manifest';

export function BundleInfo({ manifest, threads }: { manifest: Manifest; threads: number }) {
  const p = manifest.provenance;
  return (
    <section className="bundle-info" aria-label="Model bundle">
      <div>
        <strong>{manifest.title}</strong> <span className="muted">({manifest.id}, {manifest.motion.fps} fps, {threads} thread{threads === 1 ? '' : 's'})</span>
      </div>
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
