// Choose a real dataset clip (to play beside the generated motion, or to reconstruct).
import type { Clip } from './clips';

export function ClipPicker({ clips, selected, onSelect, label = 'Dataset clip to compare' }: {
  clips: Clip[]; selected: string; onSelect: (id: string) => void; label?: string;
}) {
  if (clips.length === 0) return null;
  return (
    <label className="field wide">
      <span>{label}</span>
      <select value={selected} onChange={(e) => onSelect(e.target.value)}>
        <option value="">(none)</option>
        {clips.map((c) => (
          <option key={c.id} value={c.id}>{c.caption || c.id}{c.style ? ` — ${c.style}` : ''}</option>
        ))}
      </select>
    </label>
  );
}
