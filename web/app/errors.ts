// Wording for what the worker reports, by kind, for people rather than developers.
import { EngineError } from '../worker/client';

const FAILED = { load: 'Could not load the model bundle', generate: 'Generation failed', reconstruct: 'Reconstruction failed' } as const;

export function describeError(err: unknown, during: keyof typeof FAILED): string {
  const message = err instanceof Error ? err.message : String(err);
  if (!(err instanceof EngineError)) return `${FAILED[during]}: ${message}`;
  switch (err.detail.kind) {
    case 'manifest': return `The model bundle's manifest is not valid: ${message}`;
    case 'file': return `A model bundle file could not be loaded: ${message}`;
    case 'model': return `A model could not be loaded: ${message}`;
    case 'text':
    case 'request': return message;
    case 'runtime': return `${FAILED[during]}: ${message}`;
  }
}
