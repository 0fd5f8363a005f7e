// The reference conversions of scripts/check_colorjs.py: colorjs.io (by the
// editors of the CSS Color specifications) and culori, both from npm, run with
// Debian's node. Reads {"rgb": [[R, G, B] 0-255, ...]} on stdin; writes, per
// library and space, one [c0, c1, c2] per colour in chromasweep's units
// (HSV/HSL: hue in degrees, S V L in [0, 1]; null where a library leaves a
// channel undefined, e.g. the hue of a grey).
// Each library keeps its own default conventions (the sRGB matrix, white,
// 203 cd/m2 media white): the deviations are what check_colorjs.py measures.
//   Oklab, OkLCh   L in [0, 1], hue in degrees (both libraries).
//   Jzazbz, ICtCp  Jz az bz and I Ct Cp as the libraries give them (both).
//   CAM16UCS       J' a' b' of CAM16-UCS from colorjs.io's CAM16 J, M, h (culori
//                  has no CAM16): J' = 1.7 J / (1 + 0.007 J), M' = ln(1 + 0.0228 M)
//                  / 0.0228, a' = M' cos h, b' = M' sin h (0, 0 where colorjs.io
//                  calls the colour achromatic: M = 0, h none). "CAM16UCS" under
//                  colorjs.io's default viewing conditions; "CAM16UCS@matched"
//                  under chromasweep's, set through colorjs.io's environment():
//                  white 100 (0.950456, 1, 1.088754), the rest as the default.
//   IPT            in neither library.
//   node colour_reference.mjs NODE_MODULES_PARENT
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const base = resolve(process.argv[2]);
const Color = (await import(pathToFileURL(base + '/node_modules/colorjs.io/dist/color.js').href)).default;
const culori = await import(pathToFileURL(base + '/node_modules/culori/src/index.js').href);
// environment() and toCam16() are exported by the CAM16 space's module only (not by dist/color.js)
const cam16 = await import(pathToFileURL(base + '/node_modules/colorjs.io/src/spaces/cam16.js').href);
const input = JSON.parse(readFileSync(0, 'utf8'));
const num = (v) => (v === null || v === undefined || Number.isNaN(v) ? null : v);
// CAM16-UCS (Li et al. 2017) from CAM16 J, M and h in degrees (h null: achromatic, M = 0)
const ucs = (J, M, h) => {
  const Mp = Math.log1p(0.0228 * M) / 0.0228, hr = num(h) === null ? 0 : (h * Math.PI) / 180;
  return [(1.7 * J) / (1 + 0.007 * J), num(h) === null ? 0 : Mp * Math.cos(hr), num(h) === null ? 0 : Mp * Math.sin(hr)];
};
// chromasweep's CAM16 viewing conditions: its white (OpenCV's), L_A = 64/pi * 0.2 cd/m2,
// Y_b = 20, average surround, D from the formula (no discounting)
const matched = cam16.environment([0.950456, 1, 1.088754], (64 / Math.PI) * 0.2, 20, 'average', false);

const out = { versions: {}, colorjs: {}, culori: {} };
out.versions.colorjs = JSON.parse(readFileSync(base + '/node_modules/colorjs.io/package.json', 'utf8')).version;
out.versions.culori = JSON.parse(readFileSync(base + '/node_modules/culori/package.json', 'utf8')).version;
const spaces = { XYZ: [], Lab: [], Luv: [], xyY: [], HSV: [], HSL: [],
  Oklab: [], OkLCh: [], CAM16UCS: [], 'CAM16UCS@matched': [], Jzazbz: [], ICtCp: [] };
const cspaces = { XYZ: [], Lab: [], xyY: [], HSV: [], HSL: [], YIQ: [], Oklab: [], OkLCh: [], Jzazbz: [], ICtCp: [] };
for (const [r, g, b] of input.rgb) {
  const c = new Color('srgb', [r / 255, g / 255, b / 255]);
  const xyz = c.to('xyz-d65').coords;
  spaces.XYZ.push(xyz.map(num));
  spaces.Lab.push(c.to('lab-d65').coords.map(num));
  spaces.Luv.push(c.to('luv').coords.map(num));
  const sum = xyz[0] + xyz[1] + xyz[2];
  spaces.xyY.push(sum > 0 ? [xyz[0] / sum, xyz[1] / sum, xyz[1]] : [null, null, xyz[1]]);
  const hsv = c.to('hsv').coords, hsl = c.to('hsl').coords;
  spaces.HSV.push([num(hsv[0]), num(hsv[1]) === null ? null : hsv[1] / 100, num(hsv[2]) === null ? null : hsv[2] / 100]);
  spaces.HSL.push([num(hsl[0]), num(hsl[1]) === null ? null : hsl[1] / 100, num(hsl[2]) === null ? null : hsl[2] / 100]);
  spaces.Oklab.push(c.to('oklab').coords.map(num));
  spaces.OkLCh.push(c.to('oklch').coords.map(num));
  const jmh = c.to('cam16-jmh').coords;
  spaces.CAM16UCS.push(ucs(jmh[0], jmh[1], jmh[2]));
  const m = cam16.toCam16(xyz, matched);
  spaces['CAM16UCS@matched'].push(ucs(m.J, m.M, m.h));
  spaces.Jzazbz.push(c.to('jzazbz').coords.map(num));
  spaces.ICtCp.push(c.to('ictcp').coords.map(num));

  const rgb = { mode: 'rgb', r: r / 255, g: g / 255, b: b / 255 };
  const x = culori.xyz65(rgb);
  cspaces.XYZ.push([num(x.x), num(x.y), num(x.z)]);
  const s = x.x + x.y + x.z;
  cspaces.xyY.push(s > 0 ? [x.x / s, x.y / s, x.y] : [null, null, x.y]);
  const l = culori.lab65(rgb);
  cspaces.Lab.push([num(l.l), num(l.a), num(l.b)]);
  const v = culori.hsv(rgb), h = culori.hsl(rgb);
  cspaces.HSV.push([num(v.h), num(v.s), num(v.v)]);
  cspaces.HSL.push([num(h.h), num(h.s), num(h.l)]);
  const q = culori.yiq(rgb);
  cspaces.YIQ.push([num(q.y), num(q.i), num(q.q)]);
  const ok = culori.oklab(rgb), oc = culori.oklch(rgb), jz = culori.jab(rgb), it = culori.itp(rgb);
  cspaces.Oklab.push([num(ok.l), num(ok.a), num(ok.b)]);
  cspaces.OkLCh.push([num(oc.l), num(oc.c), num(oc.h)]);
  cspaces.Jzazbz.push([num(jz.j), num(jz.a), num(jz.b)]);
  cspaces.ICtCp.push([num(it.i), num(it.t), num(it.p)]);
}
out.colorjs = spaces;
out.culori = cspaces;
process.stdout.write(JSON.stringify(out));
