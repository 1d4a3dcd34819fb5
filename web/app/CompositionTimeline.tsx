// The timeline of a chained or composed motion, under the player: a row of segments (their base prompts),
// a row of part prompts when a segment composes, and the seams marked over both.
import type { Composition } from '../engine/api';
import { timelineRows } from './chain';

export function CompositionTimeline({ composition, columnNames, frameCount }: {
  composition: Composition; columnNames: readonly string[]; frameCount: number;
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
              <div key={i} className="timeline-block" data-testid="timeline-segment" title={b.title}
                data-start-frame={b.startFrame} data-end-frame={b.endFrame}
                style={{ left: pct(b.startFrame), width: pct(b.endFrame - b.startFrame) }}>
                <span>{b.label}</span>
              </div>
            ))}
            {composition.seams.map((s, j) => (
              <div key={`seam-${j}`} className="timeline-seam" data-testid="timeline-seam"
                title={`Seam ${j + 1}: frames ${s.startFrame}-${s.endFrame - 1} in-betweened (seed ${s.seed})`}
                style={{ left: pct(s.startFrame), width: pct(Math.max(1, s.endFrame - s.startFrame)) }} />
            ))}
          </div>
        </div>
      ))}
    </section>
  );
}
