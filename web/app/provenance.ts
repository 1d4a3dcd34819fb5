// What made a generated motion, as the motion file records it (contracts/motion.schema.json, provenance).
import type { GeneratorSpec, Manifest } from '../contracts/manifest';
import type { GenerateRequest, GenerateResult } from '../engine/api';
import type { Provenance } from '../export/motionJson';

export const APP_NAME = 'MotionScribe 0.1.0';

export function generationProvenance(request: GenerateRequest, result: GenerateResult, spec: GeneratorSpec, manifest: Manifest): Provenance {
  const { temperature = 1, topK = 0, topP = 1, guidance = 1, steps } = request;
  return {
    source: 'generated', created: new Date().toISOString(), app: APP_NAME, prompt: request.text,
    generator: { id: spec.id, title: spec.title, kind: spec.kind }, seed: result.seed, duration: request.seconds,
    token_count: result.tokens.length / result.columns,
    sampling: { temperature, top_k: topK, top_p: topP, guidance_scale: guidance, ...(steps !== undefined && { steps }) },
    bundle: {
      id: manifest.id, title: manifest.title,
      ...(manifest.provenance.code_version && { code_version: manifest.provenance.code_version }),
      ...(manifest.provenance.created && { created: manifest.provenance.created }),
    },
  };
}
