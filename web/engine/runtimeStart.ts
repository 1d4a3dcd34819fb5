// Starting ONNX Runtime's WebAssembly backend (fetching and compiling its WASM, starting its threads) on purpose,
// before any model's bytes are in: ORT-web has no call for that, and starts it inside the first
// InferenceSession.create, so the engine creates a session of a one-node graph built here (Identity, float in, out).
// Loading a bundle starts it beside the manifest's fetch and the files' reads instead of after them.
import { ort } from './session';
import { timed } from './phases';

/** Protocol Buffers field `field` holding `value`: a varint (number) or length-delimited bytes (string or bytes). */
function field(field: number, value: number | string | Uint8Array): number[] {
  const varint = (n: number) => {
    const out: number[] = [];
    for (; n > 0x7f; n = Math.floor(n / 128)) out.push((n & 0x7f) | 0x80);
    out.push(n);
    return out;
  };
  if (typeof value === 'number') return [...varint(field << 3), ...varint(value)];
  const bytes = typeof value === 'string' ? new TextEncoder().encode(value) : value;
  return [...varint((field << 3) | 2), ...varint(bytes.length), ...bytes];
}
const message = (...fields: number[][]) => new Uint8Array(fields.flat());

/** An ONNX model (ModelProto, IR 8, opset 13): y = Identity(x), both float tensors of any shape. */
export function identityModel(): Uint8Array {
  const floatTensor = message(field(1, message(field(1, 1)))); // TypeProto { tensor_type { elem_type: FLOAT } }
  const valueInfo = (name: string) => message(field(1, name), field(2, floatTensor));
  const node = message(field(1, 'x'), field(2, 'y'), field(4, 'Identity'));
  const graph = message(field(1, node), field(2, 'start'), field(11, valueInfo('x')), field(12, valueInfo('y')));
  return message(field(1, 8), field(7, graph), field(8, message(field(2, 13))));
}

let started: Promise<void> | null = null;

/**
 * Starts ORT's backend with the settings configureRuntime set (call that first): once; later calls share the
 * first's promise. A failure is left for the first real session to report, as it did before (createSession).
 */
export function startRuntime(): Promise<void> {
  started ??= timed('runtime start', async () => {
    const session = await ort.InferenceSession.create(identityModel(), { executionProviders: ['wasm'] });
    await session.release();
  }).catch(() => {});
  return started;
}
