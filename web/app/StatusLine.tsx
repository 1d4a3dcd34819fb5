// One line saying what the engine is doing, and errors in a banner that does not replace the work.
export type Status =
  | { kind: 'idle'; message: string }
  | { kind: 'busy'; message: string }
  | { kind: 'error'; message: string };

export function StatusLine({ status, onDismiss }: { status: Status; onDismiss: () => void }) {
  if (status.kind === 'error') {
    return (
      <div className="error" role="alert" data-testid="error">
        <span>{status.message}</span>
        <button type="button" onClick={onDismiss} aria-label="Dismiss">×</button>
      </div>
    );
  }
  return <p className={`status ${status.kind}`} role="status" data-testid="status">{status.message}</p>;
}
