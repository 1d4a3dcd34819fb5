// What made a generated motion, as the motion file records it (contracts/motion.schema.json, provenance).
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import type { ChainRequest, GenerateRequest, GenerateResult } from '../engine/api';
import type { EditProvenance, Provenance } from '../export/motionJson';

export const APP_NAME = 'MotionScribe 0.1.0';

/** The motion file's `units` for a bundle's motions: its id and normalisation. */
export function bundleUnits(manifest: Manifest): string {
  const norm = manifest.motion.normalisation;
  return `${manifest.id} motion units: origin ${norm.origin}; unit ${norm.unit}; y ${norm.y_axis}`;
}

/** A motion's provenance with the edits made since (none: as it was). */
export function withEdits(provenance: Provenance, edits: readonly EditProvenance[] | undefined): Provenance {
  return edits && edits.length ? { ...provenance, edits: [...edits] } : provenance;
}

/** A chain's segments as one prompt ("walk while waving, then bow"), for captions and provenance. */
export function chainPrompt(request: ChainRequest): string {
  return request.segments.map((s) => (s.part ? `${s.text} while ${s.part.text}` : s.text)).join(', then ');
}

/** Provenance of a chained or composed generation: the plain fields plus every segment and seam. */
export function chainProvenance(request: ChainRequest, result: GenerateResult, spec: GeneratorSpec, manifest: Manifest): Provenance {
  const fixed = request.segments.every((s) => s.seconds !== 'auto');
  const seconds = fixed ? request.segments.reduce((sum, s) => sum + (s.seconds as number), 0) : 'auto';
  const plain = generationProvenance({ ...request, text: chainPrompt(request), seconds }, result, spec, manifest);
  const composition = result.composition ?? { segments: [], seams: [] };
  return {
    ...plain,
    chain: {
      segments: composition.segments.map((s) => ({
        prompt: s.text, duration: s.seconds, seed: s.seed, start_frame: s.startFrame, end_frame: s.endFrame,
        ...(s.part && { part: { prompt: s.part.text, parts: s.part.parts, seed: s.part.seed } }),
      })),
      seams: composition.seams.map((s) => ({ start_frame: s.startFrame, end_frame: s.endFrame, seed: s.seed })),
    },
  };
}

export function generationProvenance(request: GenerateRequest, result: GenerateResult, spec: GeneratorSpec, manifest: Manifest): Provenance {
  const { temperature = 1, topK = 0, topP = 1, guidance = 1, steps } = request;
  return {
    source: 'generated', created: new Date().toISOString(), app: APP_NAME, prompt: request.text,
    generator: { id: spec.id, title: spec.title, kind: spec.kind }, seed: result.seed,
    ...(result.style && { style: result.style }), duration: request.seconds,
    token_count: result.tokens.length / result.columns,
    sampling: { temperature, top_k: topK, top_p: topP, guidance_scale: guidance, ...(steps !== undefined && { steps }) },
    bundle: {
      id: manifest.id, title: manifest.title,
      ...(manifest.provenance.code_version && { code_version: manifest.provenance.code_version }),
      ...(manifest.provenance.created && { created: manifest.provenance.created }),
    },
  };
}
