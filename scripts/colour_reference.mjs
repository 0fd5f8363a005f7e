// The reference conversions of scripts/check_colorjs.py: colorjs.io (by the
// editors of the CSS Color specifications) and culori, both from npm, run with
// Debian's node. Reads {"rgb": [[R, G, B] 0-255, ...]} on stdin; writes, per
// library and space, one [c0, c1, c2] per colour in chromasweep's units
// (HSV/HSL: hue in degrees, S V L in [0, 1]; null where a library leaves a
// channel undefined, e.g. the hue of a grey).
//   node colour_reference.mjs NODE_MODULES_PARENT
import { readFileSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const base = resolve(process.argv[2]);
const Color = (await import(pathToFileURL(base + '/node_modules/colorjs.io/dist/color.js').href)).default;
const culori = await import(pathToFileURL(base + '/node_modules/culori/src/index.js').href);
const input = JSON.parse(readFileSync(0, 'utf8'));
const num = (v) => (v === null || v === undefined || Number.isNaN(v) ? null : v);

const out = { versions: {}, colorjs: {}, culori: {} };
out.versions.colorjs = JSON.parse(readFileSync(base + '/node_modules/colorjs.io/package.json', 'utf8')).version;
out.versions.culori = JSON.parse(readFileSync(base + '/node_modules/culori/package.json', 'utf8')).version;
const spaces = { XYZ: [], Lab: [], Luv: [], xyY: [], HSV: [], HSL: [] };
const cspaces = { XYZ: [], Lab: [], xyY: [], HSV: [], HSL: [], YIQ: [] };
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
}
out.colorjs = spaces;
out.culori = cspaces;
process.stdout.write(JSON.stringify(out));
