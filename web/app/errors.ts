// Wording for what the worker reports, by kind, for people rather than developers.
import { EngineError } from '../worker/client';

export function describeError(err: unknown, during: 'load' | 'generate'): string {
  const message = err instanceof Error ? err.message : String(err);
  if (!(err instanceof EngineError)) return during === 'load' ? `Could not load the model bundle: ${message}` : `Generation failed: ${message}`;
  switch (err.detail.kind) {
    case 'manifest': return `The model bundle's manifest is not valid: ${message}`;
    case 'file': return `A model bundle file could not be loaded: ${message}`;
    case 'model': return `A model could not be loaded: ${message}`;
    case 'text':
    case 'request': return message;
    case 'runtime': return during === 'load' ? `Could not load the model bundle: ${message}` : `Generation failed: ${message}`;
  }
}
