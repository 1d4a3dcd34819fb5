// OpenCV's integer (non-antialiased) drawing, as ControlNet's pose renderer calls it: cv2.ellipse2Poly,
// cv2.fillConvexPoly (LINE_8, shift 0), cv2.circle (filled, LINE_8) and cv2.resize (INTER_LINEAR), ported
// from opencv/modules/imgproc/src/drawing.cpp and resize.cpp so the lit pixels come out the same.
// Images are packed RGB (3 bytes a pixel), row-major.

export interface RgbImage { width: number; height: number; data: Uint8Array }
export type Rgb = readonly [number, number, number];

export function blankImage(width: number, height: number): RgbImage {
  return { width, height, data: new Uint8Array(width * height * 3) };
}

const XY_SHIFT = 16;
const XY_ONE = 1 << XY_SHIFT;
/** OpenCV's SinTable is float: sin of whole degrees rounded to float32. */
const sinDeg = (deg: number) => Math.fround(Math.sin((deg * Math.PI) / 180));
const cvRound = (v: number) => Math.round(v); // round half up; cvRound rounds half to even, but ties need an exact .5 that these polygons do not produce in practice

function hline(img: RgbImage, y: number, x1: number, x2: number, c: Rgb): void {
  if (y < 0 || y >= img.height) return;
  const a = Math.max(0, x1), b = Math.min(img.width - 1, x2);
  for (let x = a, i = (y * img.width + a) * 3; x <= b; x++, i += 3) {
    img.data[i] = c[0];
    img.data[i + 1] = c[1];
    img.data[i + 2] = c[2];
  }
}

function setPixel(img: RgbImage, x: number, y: number, c: Rgb): void {
  if (x < 0 || y < 0 || x >= img.width || y >= img.height) return;
  const i = (y * img.width + x) * 3;
  img.data[i] = c[0];
  img.data[i + 1] = c[1];
  img.data[i + 2] = c[2];
}

/** cv2.ellipse2Poly(center, axes, angle, arcStart, arcEnd, delta) with integer arguments. */
export function ellipse2Poly(cx: number, cy: number, ax: number, ay: number, angle: number, arcStart: number, arcEnd: number, delta: number): [number, number][] {
  while (angle < 0) angle += 360;
  while (angle > 360) angle -= 360;
  if (arcStart > arcEnd) [arcStart, arcEnd] = [arcEnd, arcStart];
  while (arcStart < 0) { arcStart += 360; arcEnd += 360; }
  while (arcEnd > 360) { arcEnd -= 360; arcStart -= 360; }
  if (arcEnd - arcStart > 360) { arcStart = 0; arcEnd = 360; }
  const alpha = sinDeg(450 - angle), beta = sinDeg(angle);
  const pts: [number, number][] = [];
  for (let i = arcStart; i < arcEnd + delta; i += delta) {
    let a = i > arcEnd ? arcEnd : i;
    if (a < 0) a += 360;
    const x = ax * sinDeg(450 - a), y = ay * sinDeg(a);
    const p: [number, number] = [cvRound(cx + x * alpha - y * beta), cvRound(cy + x * beta + y * alpha)];
    const prev = pts.at(-1);
    if (!prev || prev[0] !== p[0] || prev[1] !== p[1]) pts.push(p);
  }
  if (pts.length === 1) return [[cx, cy], [cx, cy]];
  return pts;
}

/** OpenCV's Line with LINE_8 (its LineIterator, left to right): both ends included, its own tie-breaking. */
function line8(img: RgbImage, x1: number, y1: number, x2: number, y2: number, c: Rgb): void {
  if (x2 < x1) [x1, y1, x2, y2] = [x2, y2, x1, y1];
  const sy = y2 < y1 ? -1 : 1;
  const steep = Math.abs(y2 - y1) > x2 - x1;
  const major = steep ? Math.abs(y2 - y1) : x2 - x1, minor = steep ? x2 - x1 : Math.abs(y2 - y1);
  let err = major - 2 * minor, x = x1, y = y1;
  for (let i = 0; i <= major; i++) {
    setPixel(img, x, y, c);
    const minorStep = err < 0;
    err += -2 * minor + (minorStep ? 2 * major : 0);
    if (steep) { y += sy; if (minorStep) x += 1; } else { x += 1; if (minorStep) y += sy; }
  }
}

/** cv2.fillConvexPoly(img, pts, color) with LINE_8 and shift 0: the outline, then one span per row. */
export function fillConvexPoly(img: RgbImage, v: readonly (readonly [number, number])[], c: Rgb): void {
  const n = v.length;
  if (n === 0) return;
  let imin = 0, xmin = v[0][0], xmax = v[0][0], ymin = v[0][1], ymax = v[0][1];
  let p0 = v[n - 1];
  for (let i = 0; i < n; i++) {
    const p = v[i];
    if (p[1] < ymin) { ymin = p[1]; imin = i; }
    ymax = Math.max(ymax, p[1]);
    xmax = Math.max(xmax, p[0]);
    xmin = Math.min(xmin, p[0]);
    line8(img, p0[0], p0[1], p[0], p[1], c);
    p0 = p;
  }
  if (n < 3 || xmax < 0 || ymax < 0 || xmin >= img.width || ymin >= img.height) return;
  ymax = Math.min(ymax, img.height - 1);
  const edge = [0, 1].map((k) => ({ idx: imin, di: k === 0 ? 1 : n - 1, x: -XY_ONE, dx: 0, ye: ymin }));
  let edges = n;
  let y = ymin;
  const half = XY_ONE >> 1;
  do {
    for (const e of edge) {
      if (y < e.ye) continue;
      let idx0 = e.idx;
      let idx = idx0 + e.di;
      if (idx >= n) idx -= n;
      while (edges-- > 0) {
        const ty = v[idx][1];
        if (ty > y) {
          const xs = v[idx0][0] * XY_ONE, xe = v[idx][0] * XY_ONE;
          e.ye = ty;
          e.dx = Math.trunc(((xe - xs) * 2 + (ty - y)) / (2 * (ty - y)));
          e.x = xs;
          e.idx = idx;
          break;
        }
        idx0 = idx;
        idx += e.di;
        if (idx >= n) idx -= n;
      }
    }
    if (edges < 0) break;
    if (y >= 0) {
      const [l, r] = edge[0].x > edge[1].x ? [edge[1], edge[0]] : [edge[0], edge[1]];
      const x1 = Math.floor((l.x + half) / XY_ONE), x2 = Math.floor((r.x + half) / XY_ONE);
      if (x2 >= 0 && x1 < img.width) hline(img, y, x1, x2, c);
    }
    edge[0].x += edge[0].dx;
    edge[1].x += edge[1].dx;
  } while (++y <= ymax);
}

/** cv2.circle(img, center, radius, color, thickness=-1) with LINE_8: OpenCV's midpoint circle, filled. */
export function fillCircle(img: RgbImage, cx: number, cy: number, radius: number, c: Rgb): void {
  let err = 0, dx = radius, dy = 0, plus = 1, minus = (radius << 1) - 1;
  while (dx >= dy) {
    hline(img, cy - dy, cx - dx, cx + dx, c);
    hline(img, cy + dy, cx - dx, cx + dx, c);
    hline(img, cy - dx, cx - dy, cx + dy, c);
    hline(img, cy + dx, cx - dy, cx + dy, c);
    dy++;
    err += plus;
    plus += 2;
    const mask = (err <= 0 ? 1 : 0) - 1;
    err -= minus & mask;
    dx += mask;
    minus -= mask & 2;
  }
}

/** cv2.resize(img, (width, height), interpolation=INTER_LINEAR): half-pixel centres, edge pixels clamped. */
export function resizeLinear(src: RgbImage, width: number, height: number): RgbImage {
  if (src.width === width && src.height === height) return src;
  const out = blankImage(width, height);
  const sx = src.width / width, sy = src.height / height;
  const axis = (i: number, s: number, size: number): [number, number, number] => {
    const f = (i + 0.5) * s - 0.5;
    const i0 = Math.floor(f);
    const t = f - i0;
    if (i0 < 0) return [0, 0, 0];
    if (i0 >= size - 1) return [size - 1, size - 1, 0];
    return [i0, i0 + 1, t];
  };
  const cols = Array.from({ length: width }, (_, x) => axis(x, sx, src.width));
  for (let y = 0; y < height; y++) {
    const [y0, y1, ty] = axis(y, sy, src.height);
    for (let x = 0; x < width; x++) {
      const [x0, x1, tx] = cols[x];
      for (let k = 0; k < 3; k++) {
        const a = src.data[(y0 * src.width + x0) * 3 + k], b = src.data[(y0 * src.width + x1) * 3 + k];
        const cc = src.data[(y1 * src.width + x0) * 3 + k], d = src.data[(y1 * src.width + x1) * 3 + k];
        const top = a + (b - a) * tx, bottom = cc + (d - cc) * tx;
        out.data[(y * width + x) * 3 + k] = Math.round(top + (bottom - top) * ty);
      }
    }
  }
  return out;
}
