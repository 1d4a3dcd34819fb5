// The widget's other pure parts: its playback clock, generator choice, request building, where its models
// are, and the export framing its export() uses.
import { describe, expect, it } from 'vitest';
import type { GeneratorSpec } from '../../web/contracts/manifest';
import { makeMotion } from '../../web/app/motion';
import { advance, clampTime, frameAt, totalSeconds } from '../../web/widget/clock';
import { exportFraming, exportMotion } from '../../web/widget/exports';
import { isManifestUrl, resolveManifestUrl } from '../../web/widget/models';
import { buildRequest, chooseGenerator } from '../../web/widget/request';

describe('clock', () => {
  it('maps seconds to frames and stops or wraps at the end', () => {
    expect(totalSeconds(40, 20)).toBe(2);
    expect(frameAt(0.5, 20, 40)).toBe(10);
    expect(frameAt(5, 20, 40)).toBe(39);
    expect(frameAt(-1, 20, 40)).toBe(0);
    expect(advance(1.5, 0.25, 2, 2, false)).toEqual({ seconds: 2, ended: true });
    expect(advance(1.5, 0.25, 2, 2, true)).toEqual({ seconds: 0, ended: false });
    expect(advance(0.5, 0.1, 0.5, 2, false)).toEqual({ seconds: 0.55, ended: false });
    expect(clampTime(9, 2)).toBe(2);
    expect(() => clampTime(Number.NaN, 2)).toThrow('currentTime must be a number of seconds');
  });
});

const gens = [
  { id: 'ar_conv2d', kind: 'autoregressive' },
  { id: 'masked_joint2d', kind: 'masked' },
] as GeneratorSpec[];

describe('chooseGenerator', () => {
  it('takes an id, else a kind (with "ar" for autoregressive), else the first', () => {
    expect(chooseGenerator(gens, 'masked_joint2d').id).toBe('masked_joint2d');
    expect(chooseGenerator(gens, 'masked').id).toBe('masked_joint2d');
    expect(chooseGenerator(gens, 'AR').id).toBe('ar_conv2d');
    expect(chooseGenerator(gens, '').id).toBe('ar_conv2d');
  });

  it('names what the bundle has when the choice matches nothing', () => {
    expect(() => chooseGenerator(gens, 'diffusion')).toThrow('no generator "diffusion"; it has "ar_conv2d" (autoregressive), "masked_joint2d" (masked)');
  });
});

describe('buildRequest', () => {
  const attrs = { prompt: 'a person bows', seed: 7, generator: 'masked', duration: 4 as const, motionStyle: '' };
  it('fills what generate() leaves out from the attributes', () => {
    expect(buildRequest({}, attrs, gens)).toEqual({ text: 'a person bows', generator: 'masked_joint2d', seconds: 4, seed: 7 });
    expect(buildRequest({ prompt: 'a jump', seconds: 'auto', seed: 1, generator: 'ar', guidance: 2 }, attrs, gens))
      .toEqual({ text: 'a jump', generator: 'ar_conv2d', seconds: 'auto', seed: 1, guidance: 2 });
  });

  it('asks for the motion-style attribute\'s style, or generate()\'s, and for none when both are empty', () => {
    expect(buildRequest({}, { ...attrs, motionStyle: 'elderly' }, gens).style).toBe('elderly');
    expect(buildRequest({ style: 'tired' }, { ...attrs, motionStyle: 'elderly' }, gens).style).toBe('tired');
    expect(buildRequest({ style: '' }, { ...attrs, motionStyle: 'elderly' }, gens)).not.toHaveProperty('style');
  });

  it('draws a whole-number seed when none is set', () => {
    const { seed } = buildRequest({}, { ...attrs, seed: null }, gens);
    expect(Number.isInteger(seed) && seed >= 0).toBe(true);
  });
});

describe('models', () => {
  it('tells a manifest URL from a bundle id', () => {
    for (const url of ['https://cdn.example/m/manifest.json', '/models/x/manifest.json', './m.json', 'models/fixtures/manifest.json?v=2']) {
      expect(isManifestUrl(url)).toBe(true);
    }
    for (const id of ['fixtures', 'bandai', '']) expect(isManifestUrl(id)).toBe(false);
  });

  const index = { default: 'bandai', bundles: [{ id: 'bandai', path: 'bandai/manifest.json', title: 'B' }, { id: 'fixtures', path: 'fixtures/manifest.json', title: 'F' }] };
  const fetchIndex = (async (url: string) => {
    expect(url).toBe('https://app.example/models/index.json');
    return new Response(JSON.stringify(index));
  }) as typeof fetch;

  it('resolves URLs against the page and ids through the models index beside the widget', async () => {
    expect(await resolveManifestUrl('m/manifest.json', 'https://host.example/blog/post', 'https://app.example/models/', fetchIndex))
      .toBe('https://host.example/blog/m/manifest.json');
    expect(await resolveManifestUrl('fixtures', 'https://host.example/', 'https://app.example/models/', fetchIndex))
      .toBe('https://app.example/models/fixtures/manifest.json');
    expect(await resolveManifestUrl('', 'https://host.example/', 'https://app.example/models/', fetchIndex))
      .toBe('https://app.example/models/bandai/manifest.json');
  });

  it('names the bundles there are when the id is unknown', async () => {
    await expect(resolveManifestUrl('nope', 'https://host.example/', 'https://app.example/models/', fetchIndex))
      .rejects.toThrow('There is no model bundle "nope" in models/index.json (available: "bandai", "fixtures")');
  });
});

describe('export', () => {
  it('starts from a preset and lets options override framing and style', () => {
    const { framing, style } = exportFraming({ preset: 'unianimate', width: 256, stickScale: 2 });
    expect(framing).toMatchObject({ width: 256, height: 768, fps: 20 });
    expect(style).toEqual({ stickScale: 2, channels: 'bgr' });
    expect(() => exportFraming({ preset: 'nope' })).toThrow('export: there is no preset "nope"');
    expect(() => exportFraming({ width: 0 })).toThrow('export: width must be a number above 0');
  });

  it('writes the app\'s motion JSON and keypoint files, and refuses unknown formats', async () => {
    const motion = makeMotion(new Float32Array(3 * 36).map((_, i) => (i % 7) / 10), 20);
    const json = await exportMotion({ motion, seed: 4, caption: 'c' }, 'motion-json');
    expect(json.name).toBe('motionscribe-4.motion.json');
    expect(JSON.parse(await json.text())).toMatchObject({ format: 'motionscribe.motion', fps: 20, caption: 'c' });
    const comfy = await exportMotion({ motion, seed: 4 }, 'comfyui', { preset: 'controlnet-512', name: 'x' });
    expect(JSON.parse(await comfy.text())).toHaveLength(3);
    const zip = await exportMotion({ motion, seed: 4 }, 'openpose');
    expect(zip.type).toBe('application/zip');
    await expect(exportMotion({ motion, seed: 4 }, 'gif')).rejects.toThrow('export: unknown format "gif"');
  });
});
