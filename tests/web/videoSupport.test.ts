// Why a video button is off: no WebCodecs, odd H.264 sizes, or a codec the encoder refuses.
import { afterEach, describe, expect, it, vi } from 'vitest';
import { videoUnsupportedReason } from '../../web/export/video';

afterEach(() => vi.unstubAllGlobals());

describe('videoUnsupportedReason', () => {
  it('names missing WebCodecs (Node has none, nor does an insecure page)', async () => {
    expect(await videoUnsupportedReason('mp4', 480, 832, 16)).toMatch(/no WebCodecs video encoder/);
  });

  it('asks for even sizes for H.264 only', async () => {
    vi.stubGlobal('VideoEncoder', { isConfigSupported: async () => ({ supported: true }) });
    expect(await videoUnsupportedReason('mp4', 481, 832, 16)).toMatch(/even width and height/);
    expect(await videoUnsupportedReason('webm', 481, 832, 16)).toBeNull();
  });

  it('reports the codec and size the encoder refuses, and nothing when it accepts', async () => {
    const asked: string[] = [];
    vi.stubGlobal('VideoEncoder', {
      isConfigSupported: async (c: { codec: string }) => { asked.push(c.codec); return { supported: !c.codec.startsWith('avc') }; },
    });
    expect(await videoUnsupportedReason('mp4', 480, 832, 16)).toBe('this browser cannot encode H.264 at 480x832');
    expect(await videoUnsupportedReason('webm', 480, 832, 16)).toBeNull();
    expect(asked.some((c) => c.startsWith('avc'))).toBe(true);
    expect(asked.some((c) => c.startsWith('vp09'))).toBe(true);
  });
});
