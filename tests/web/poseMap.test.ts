// The ControlNet pose-map renderer's pure parts (the pixel comparison with controlnet_aux itself is
// tests/python/test_posemap_controlnet.py on the goldens e2e/posemap.spec.ts writes).
import { describe, expect, it } from 'vitest';
import { JOINT_COLORS, LIMB_COLORS } from '../../web/contracts/skeleton';
import { blankImage, ellipse2Poly, fillCircle, resizeLinear } from '../../web/render/cvRaster';
import { drawingSize, renderPoseMap } from '../../web/render/poseMap';

function colourCounts(rgba: Uint8ClampedArray): Map<string, number> {
  const m = new Map<string, number>();
  for (let i = 0; i < rgba.length; i += 4) {
    const k = `${rgba[i]},${rgba[i + 1]},${rgba[i + 2]}`;
    m.set(k, (m.get(k) ?? 0) + 1);
  }
  return m;
}

describe('OpenCV integer drawing', () => {
  it('a filled radius-4 circle lights the 49 pixels OpenCV lights', () => {
    const img = blankImage(20, 20);
    fillCircle(img, 10, 10, 4, [255, 0, 0]);
    const rows = Array.from({ length: 20 }, (_, y) => Array.from({ length: 20 }, (_, x) => img.data[(y * 20 + x) * 3]).filter((v) => v).length);
    expect(rows.slice(6, 15)).toEqual([1, 5, 7, 7, 9, 7, 7, 5, 1]);
  });

  it('ellipse2Poly gives integer vertices every degree, consecutive repeats dropped, closed', () => {
    const pts = ellipse2Poly(50, 50, 20, 4, 30, 0, 360, 1);
    expect(pts[0]).toEqual([67, 60]); // 50 + 20 cos 30, 50 + 20 sin 30, rounded
    expect(pts.at(-1)).toEqual(pts[0]);
    expect(pts.length).toBeLessThan(361);
    for (let i = 1; i < pts.length; i++) expect(pts[i]).not.toEqual(pts[i - 1]);
  });

  it('resizes as cv2.resize INTER_LINEAR: half-pixel centres, clamped edges', () => {
    const src = { width: 2, height: 1, data: new Uint8Array([0, 0, 0, 100, 100, 100]) };
    const up = resizeLinear(src, 4, 1);
    expect(Array.from(up.data.filter((_, i) => i % 3 === 0))).toEqual([0, 25, 75, 100]);
  });
});

describe('renderPoseMap', () => {
  it('draws at 512 on the short side, sides rounded to 64', () => {
    expect(drawingSize(512, 512)).toEqual([512, 512]);
    expect(drawingSize(768, 512)).toEqual([768, 512]);
    expect(drawingSize(576, 1024)).toEqual([512, 896]);
    expect(drawingSize(480, 832)).toEqual([512, 896]);
    expect(drawingSize(720, 1280)).toEqual([512, 896]);
  });

  it('one limb: its colour at 60% between the joints, the joints at full colour; black elsewhere; BGR swaps', () => {
    const pts = new Array(36).fill(NaN);
    pts[2] = 100; pts[3] = 100; // neck
    pts[4] = 300; pts[5] = 100; // right shoulder
    const rgba = renderPoseMap(pts, 512, 512);
    const counts = colourCounts(rgba);
    expect([...counts.keys()].sort()).toEqual(['0,0,0', JOINT_COLORS[1].join(','), JOINT_COLORS[2].join(','), LIMB_COLORS[0].map((c) => Math.trunc(c * 0.6)).join(',')].sort());
    const at = (x: number, y: number) => Array.from(rgba.subarray((y * 512 + x) * 4, (y * 512 + x) * 4 + 3));
    expect(at(200, 100)).toEqual([153, 0, 0]);
    expect(at(200, 104)).toEqual([153, 0, 0]); // stickwidth 4: the ellipse's half-width
    expect(at(200, 106)).toEqual([0, 0, 0]);
    expect(at(100, 100)).toEqual([...JOINT_COLORS[1]]);
    const thick = renderPoseMap(pts, 512, 512, { stickScale: 2, channels: 'bgr' });
    expect(Array.from(thick.subarray((107 * 512 + 200) * 4, (107 * 512 + 200) * 4 + 3))).toEqual([0, 0, 153]);
  });
});
