// The timeline of a chained or composed motion, under the player: a row of segments (their base prompts),
// a row of part prompts when a segment composes, and the seams marked over both. A click on a segment or a
// seam selects its steps for editing.
import type { Composition } from '../engine/api';
import { timelineRows } from './chain';

export function CompositionTimeline({ composition, columnNames, frameCount, onSelect }: {
  composition: Composition; columnNames: readonly string[]; frameCount: number;
  /** Selects token steps [start, end) (a segment's or a seam's) in the editor. */
  onSelect?: (start: number, end: number, columns: readonly number[]) => void;
}) {
  const pct = (frame: number) => `${(100 * frame) / frameCount}%`;
  const rows = timelineRows(composition, columnNames);
  return (
    <section className="composition-timeline" data-testid="composition-timeline" aria-label="Segments and seams">
      {rows.map((row) => (
        <div key={row.kind} className={`timeline-row ${row.kind}`} data-testid="timeline-row" data-row={row.kind}>
          <span className="timeline-label muted small">{row.label}</span>
          <div className="timeline-track">
            {row.blocks.map((b, i) => (
              <button type="button" key={i} className="timeline-block" data-testid="timeline-segment" title={`${b.title}: click to select it`}
                data-start-frame={b.startFrame} data-end-frame={b.endFrame} disabled={!onSelect}
                onClick={() => onSelect?.(b.startStep, b.endStep, b.columns)}
                style={{ left: pct(b.startFrame), width: pct(b.endFrame - b.startFrame) }}>
                {b.label}
              </button>
            ))}
            {composition.seams.map((s, j) => (
              <button type="button" key={`seam-${j}`} className="timeline-seam" data-testid="timeline-seam" disabled={!onSelect}
                aria-label={`Seam ${j + 1}`} title={`Seam ${j + 1}: frames ${s.startFrame}-${s.endFrame - 1} in-betweened (seed ${s.seed}): click to select it`}
                onClick={() => onSelect?.(s.startStep, s.endStep, [])}
                style={{ left: pct(s.startFrame), width: pct(Math.max(1, s.endFrame - s.startFrame)) }} />
            ))}
          </div>
        </div>
      ))}
    </section>
  );
}
