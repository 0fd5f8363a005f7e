// The reference conversions of scripts/check_colorjs.py: colorjs.io (by the
// editors of the CSS Color specifications), culori and color-space (the
// "colorjs/color-space" collection), all from npm, run with Debian's node.
// Reads {"rgb": [[R, G, B] 0-255, ...]} on stdin; writes, per library present
// in NODE_MODULES_PARENT/node_modules and per space, one [c0, c1, ...] per
// colour in chromasweep's channel order and units (HSV/HSL/HSI: hue in degrees,
// the rest in [0, 1]; null where a library leaves a channel undefined, e.g. the
// hue of a grey). A library that is not installed is left out ("missing").
// Each library keeps its own default conventions (the sRGB matrix, white,
// 203 cd/m2 media white): the deviations are what check_colorjs.py measures.
//   Oklab, OkLCh   L in [0, 1], hue in degrees (all three).
//   Jzazbz, ICtCp  Jz az bz and I Ct Cp as the libraries give them (all three).
//   CAM16UCS       colorjs.io: J' a' b' of CAM16-UCS from its CAM16 J, M, h (culori
//                  has no CAM16): J' = 1.7 J / (1 + 0.007 J), M' = ln(1 + 0.0228 M)
//                  / 0.0228, a' = M' cos h, b' = M' sin h (0, 0 where colorjs.io
//                  calls the colour achromatic: M = 0, h none). "CAM16UCS" under
//                  colorjs.io's default viewing conditions; "CAM16UCS@matched"
//                  under chromasweep's, set through colorjs.io's environment():
//                  white 100 (0.950456, 1, 1.088754), the rest as the default.
//                  color-space: its own CAM16 -> CAM16-UCS edge, under its default
//                  viewing conditions (xyz -> cam16) and, "CAM16UCS@matched", under
//                  chromasweep's, through its environment() and toCam16().
//   color-space    every space through its own direct edges, so the route is
//                  known: rgb -> X for the spaces on gamma-encoded RGB (HSV, HSL,
//                  HSI, YIQ, YUV, YES, I1I2I3 = its "ohta", rg, CMY, Oklab, OkLCh),
//                  rgb -> xyz -> X for the CIE ones (XYZ, xyY, Lab = its "lab-d65"
//                  (its "lab" is CSS's D50 Lab), Luv, UVW, Jzazbz, ICtCp, IPT,
//                  CAM16), rescaled from its ranges (0-255, 0-100) to chromasweep's.
//   node colour_reference.mjs NODE_MODULES_PARENT
import { existsSync, readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const base = resolve(process.argv[2]);
const modules = base + '/node_modules/';
const present = (pkg) => existsSync(modules + pkg + '/package.json');
const load = async (file) => import(pathToFileURL(modules + file).href);
const version = (pkg) => JSON.parse(readFileSync(modules + pkg + '/package.json', 'utf8')).version;
const input = JSON.parse(readFileSync(0, 'utf8'));
const num = (v) => (v === null || v === undefined || Number.isNaN(v) ? null : v);
const scaled = (v, s) => (num(v) === null ? null : v / s);
// CAM16-UCS (Li et al. 2017) from CAM16 J, M and h in degrees (h null: achromatic, M = 0)
const ucs = (J, M, h) => {
  const Mp = Math.log1p(0.0228 * M) / 0.0228, hr = num(h) === null ? 0 : (h * Math.PI) / 180;
  return [(1.7 * J) / (1 + 0.007 * J), num(h) === null ? 0 : Mp * Math.cos(hr), num(h) === null ? 0 : Mp * Math.sin(hr)];
};
// chromasweep's CAM16 viewing conditions: its white (OpenCV's), L_A = 64/pi * 0.2 cd/m2,
// Y_b = 20, average surround, D from the formula (no discounting)
const OUR_WHITE = [0.950456, 1, 1.088754];
const OUR_LA = (64 / Math.PI) * 0.2, OUR_YB = 20;

async function colorjs() {
  const Color = (await load('colorjs.io/dist/color.js')).default;
  // environment() and toCam16() are exported by the CAM16 space's module only (not by dist/color.js)
  const cam16 = await load('colorjs.io/src/spaces/cam16.js');
  const matched = cam16.environment(OUR_WHITE, OUR_LA, OUR_YB, 'average', false);
  const spaces = { XYZ: [], Lab: [], Luv: [], xyY: [], HSV: [], HSL: [],
    Oklab: [], OkLCh: [], CAM16UCS: [], 'CAM16UCS@matched': [], Jzazbz: [], ICtCp: [] };
  for (const [r, g, b] of input.rgb) {
    const c = new Color('srgb', [r / 255, g / 255, b / 255]);
    const xyz = c.to('xyz-d65').coords;
    spaces.XYZ.push(xyz.map(num));
    spaces.Lab.push(c.to('lab-d65').coords.map(num));
    spaces.Luv.push(c.to('luv').coords.map(num));
    const sum = xyz[0] + xyz[1] + xyz[2];
    spaces.xyY.push(sum > 0 ? [xyz[0] / sum, xyz[1] / sum, xyz[1]] : [null, null, xyz[1]]);
    const hsv = c.to('hsv').coords, hsl = c.to('hsl').coords;
    spaces.HSV.push([num(hsv[0]), scaled(hsv[1], 100), scaled(hsv[2], 100)]);
    spaces.HSL.push([num(hsl[0]), scaled(hsl[1], 100), scaled(hsl[2], 100)]);
    spaces.Oklab.push(c.to('oklab').coords.map(num));
    spaces.OkLCh.push(c.to('oklch').coords.map(num));
    const jmh = c.to('cam16-jmh').coords;
    spaces.CAM16UCS.push(ucs(jmh[0], jmh[1], jmh[2]));
    const m = cam16.toCam16(xyz, matched);
    spaces['CAM16UCS@matched'].push(ucs(m.J, m.M, m.h));
    spaces.Jzazbz.push(c.to('jzazbz').coords.map(num));
    spaces.ICtCp.push(c.to('ictcp').coords.map(num));
  }
  return spaces;
}

async function culori() {
  const culori = await load('culori/src/index.js');
  const spaces = { XYZ: [], Lab: [], xyY: [], HSV: [], HSL: [], YIQ: [], Oklab: [], OkLCh: [], Jzazbz: [], ICtCp: [] };
  for (const [r, g, b] of input.rgb) {
    const rgb = { mode: 'rgb', r: r / 255, g: g / 255, b: b / 255 };
    const x = culori.xyz65(rgb);
    spaces.XYZ.push([num(x.x), num(x.y), num(x.z)]);
    const s = x.x + x.y + x.z;
    spaces.xyY.push(s > 0 ? [x.x / s, x.y / s, x.y] : [null, null, x.y]);
    const l = culori.lab65(rgb);
    spaces.Lab.push([num(l.l), num(l.a), num(l.b)]);
    const v = culori.hsv(rgb), h = culori.hsl(rgb);
    spaces.HSV.push([num(v.h), num(v.s), num(v.v)]);
    spaces.HSL.push([num(h.h), num(h.s), num(h.l)]);
    const q = culori.yiq(rgb);
    spaces.YIQ.push([num(q.y), num(q.i), num(q.q)]);
    const ok = culori.oklab(rgb), oc = culori.oklch(rgb), jz = culori.jab(rgb), it = culori.itp(rgb);
    spaces.Oklab.push([num(ok.l), num(ok.a), num(ok.b)]);
    spaces.OkLCh.push([num(oc.l), num(oc.c), num(oc.h)]);
    spaces.Jzazbz.push([num(jz.j), num(jz.a), num(jz.b)]);
    spaces.ICtCp.push([num(it.i), num(it.t), num(it.p)]);
  }
  return spaces;
}

async function colorSpace() {
  const space = (await load('color-space/index.js')).default;
  // environment() and toCam16() of its CAM16 module (the hub exposes only the default conditions)
  const cam16 = await load('color-space/spaces/cam16.js');
  const matched = cam16.environment(OUR_WHITE, OUR_LA, OUR_YB, 'average', false);
  const toUcs = space.cam16['cam16-ucs'];
  const { rgb, xyz } = space;
  const div = (v, s) => Array.from(v, (c) => scaled(c, s));
  const polar = (v) => [num(v[0]), scaled(v[1], 100), scaled(v[2], 100)];  // H 0-360, S, V/L/I 0-100
  const spaces = { XYZ: [], xyY: [], Lab: [], Luv: [], UVW: [], HSV: [], HSL: [], HSI: [], YIQ: [], YUV: [],
    YES: [], I1I2I3: [], rg: [], CMY: [], Oklab: [], OkLCh: [], Jzazbz: [], ICtCp: [], IPT: [],
    CAM16UCS: [], 'CAM16UCS@matched': [] };
  for (const [r, g, b] of input.rgb) {
    const [X, Y, Z] = rgb.xyz(r, g, b);  // 0-100
    spaces.XYZ.push(div([X, Y, Z], 100));
    const xyy = xyz.xyy(X, Y, Z);
    spaces.xyY.push([num(xyy[0]), num(xyy[1]), scaled(xyy[2], 100)]);
    spaces.Lab.push(div(xyz['lab-d65'](X, Y, Z), 1));
    spaces.Luv.push(div(xyz.luv(X, Y, Z), 1));
    spaces.UVW.push(div(xyz.uvw(X, Y, Z), 1));
    spaces.HSV.push(polar(rgb.hsv(r, g, b)));
    spaces.HSL.push(polar(rgb.hsl(r, g, b)));
    spaces.HSI.push(polar(rgb.hsi(r, g, b)));
    spaces.YIQ.push(div(rgb.yiq(r, g, b), 1));
    spaces.YUV.push(div(rgb.yuv(r, g, b), 1));
    spaces.YES.push(div(rgb.yes(r, g, b), 1));
    spaces.I1I2I3.push(div(rgb.ohta(r, g, b), 255));
    spaces.rg.push(div(rgb.rg(r, g, b), 1));
    spaces.CMY.push(div(rgb.cmy(r, g, b), 100));
    spaces.Oklab.push(div(rgb.oklab(r, g, b), 1));
    spaces.OkLCh.push(div(rgb.oklch(r, g, b), 1));
    spaces.Jzazbz.push(div(xyz.jzazbz(X, Y, Z), 1));
    spaces.ICtCp.push(div(xyz.ictcp(X, Y, Z), 1));
    spaces.IPT.push(div(xyz.ipt(X, Y, Z), 1));
    spaces.CAM16UCS.push(div(toUcs(...xyz.cam16(X, Y, Z)), 1));
    const m = cam16.toCam16([X, Y, Z], matched);
    spaces['CAM16UCS@matched'].push(div(toUcs(m.J, m.M, m.h), 1));
  }
  return spaces;
}

const LIBRARIES = { colorjs: ['colorjs.io', colorjs], culori: ['culori', culori], colorspace: ['color-space', colorSpace] };
const out = { versions: {}, missing: [] };
for (const [key, [pkg, convert]] of Object.entries(LIBRARIES)) {
  if (!present(pkg)) {
    out.missing.push(pkg);
    continue;
  }
  out.versions[key] = version(pkg);
  out[key] = await convert();
}
process.stdout.write(JSON.stringify(out));
