// When a model bundle fails to load, links to the others in models/index.json: a broken bundle (a missing or
// damaged file, a manifest for another version) leaves the rest of the app one click away.
import { useEffect, useState } from 'react';
import { modelsRoot, parseBundleIndex, type BundleEntry } from './bundles';

export function OtherBundles({ failedId }: { failedId: string | null }) {
  const [others, setOthers] = useState<BundleEntry[]>([]);
  useEffect(() => {
    const where = `${modelsRoot()}index.json`;
    fetch(where)
      .then((r) => (r.ok ? r.json() : null))
      .then((json) => {
        const index = parseBundleIndex(json, where);
        setOthers(index.bundles.filter((b) => b.id !== (failedId ?? index.default)));
      })
      .catch(() => setOthers([])); // no index either: the error above already says why nothing loads
  }, [failedId]);
  if (others.length === 0) return null;
  const link = (id: string) => {
    const params = new URLSearchParams(window.location.search);
    params.set('models', id);
    return `?${params}`;
  };
  return (
    <nav className="other-bundles" aria-label="Other model bundles" data-testid="other-bundles">
      Load another model bundle instead:{' '}
      {others.map((b, i) => (
        <span key={b.id}>{i > 0 && ', '}<a href={link(b.id)}>{b.title}</a></span>
      ))}
    </nav>
  );
}
