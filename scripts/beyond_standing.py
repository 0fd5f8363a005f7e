#!/usr/bin/env python3
"""Where the spaces beyond the study stand, per colour, from a database's rankings (docs/beyond.md).

Usage: beyond_standing.py DB NODE [MEASURE]
NODE is the detection node the rankings are of (backproject, backproject_cv);
MEASURE f_measure (default), ap, recall or precision. Prints a Markdown table:
per colour (and over all colours) the best configuration, how many are tied
with it, and the best of the study's 21, of the spaces beyond it and of the
learned ones, each with its 95 % interval, rank and whether it is tied.
Colours where every configuration scores 0 are left out.
"""
import sqlite3, sys
db, node = sys.argv[1], sys.argv[2]
measure = sys.argv[3] if len(sys.argv) > 3 else 'f_measure'
con = sqlite3.connect(db)
study = "RGB XYZ I1I2I3 HSI YIQ Lab YCrCb rg HSV C1C2C3 Opp Nopp Copp Luv xyz YES CMY YUV HSL UVW xyY".split()
learned = ["FisherLin", "FisherLog"]
rows = con.execute("select subset, space, normalised, value, lo, hi, rank, tied from rankings where analysis='detectability' and measure=? and scope='combined' and node=? order by subset, rank", (measure, node)).fetchall()
by = {}
for r in rows: by.setdefault(r[0], []).append(r)
def lab(r): return r[1] + ("'" if r[2] else "")
def fmt(r): return f"{lab(r)} {r[3]:.3f} [{r[4]:.3f}, {r[5]:.3f}]"
print("| colour | best | tied with it | best of the study's | best beyond (rank) | best learned (rank) |")
print("|---|---|---:|---|---|---|")
order = sorted(by, key=lambda s: (s != '', s))
for s in order:
    rs = by[s]
    best = rs[0]
    if best[3] == 0: continue
    n = len(rs); tied = sum(1 for r in rs if r[7])
    st = next(r for r in rs if r[1] in study)
    be = next((r for r in rs if r[1] not in study and r[1] not in learned), None)
    le = next((r for r in rs if r[1] in learned), None)
    t = lambda r: (" **tied**" if r[7] else "")
    cell = lambda r: f"{fmt(r)} ({r[6]}){t(r)}" if r else ""
    print(f"| {s or 'all colours'} | {fmt(best)} | {tied} of {n} | {fmt(st)}{t(st)} | {cell(be)} | {cell(le)} |")
