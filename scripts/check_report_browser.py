#!/usr/bin/env python3
"""Browser check of the HTML report (ctest optional.chromium_report).

Usage: check_report_browser.py CHROMASWEEP_BINARY
Runs a small experiment (renders, detectability, discriminability, a search),
writes its report with `chromasweep report --out`, opens index.html in
headless Chromium (Debian's chromium, `make deps-optional`) and checks the
screenshot is a page, not a blank: enough non-white pixels, many colours,
and the charts' bar colours present (the SVG figures were loaded and drawn).
The same measures on a blank page must fail, so the check can fail.
Exit 77 (skipped) if Chromium is not installed.
"""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"]

MANIFEST = {
    "experiment": "browser", "nodes": {
        "render": {"stage": "render", "params": {"width": 160, "height": 128, "shape": "cube", "camera": 0}, "sweep": {"lighting": [0, 20]}},
        "reference": {"stage": "render", "params": {"width": 160, "height": 128, "shape": "cube", "camera": 0, "lighting": 54}},
        "normalise": {"stage": "normalise", "inputs": ["render"], "sweep": {"mode": ["none", "pixelwise"]}},
        "reference_normalise": {"stage": "normalise", "inputs": ["reference"], "sweep": {"mode": ["none", "pixelwise"]}},
        "convert": {"stage": "convert", "inputs": ["normalise"], "sweep": {"space": ["RGB", "HSV", "C1C2C3", "Lab"]}},
        "reference_convert": {"stage": "convert", "inputs": ["reference_normalise"], "sweep": {"space": ["RGB", "HSV", "C1C2C3", "Lab"]}},
        "template": {"stage": "template", "inputs": ["reference_convert"]},
        "backproject": {"stage": "backproject", "inputs": ["convert", "template"], "sweep": {"bins": [32, 64]}},
        "cluster": {"stage": "cluster", "inputs": ["convert"]},
        "search": {"stage": "search", "params": {"target": "red can", "width": 160, "height": 128},
                   "zip": [{"space": ["C1C2C3", "none"], "normalised": [False, False]}]}}}

# The report's first chart colours (pipeline/report/svg.cpp palette): recall, precision.
BAR_COLOURS = [(0x00, 0x72, 0xB2), (0xE6, 0x9F, 0x00)]


def read_png(path):
    """8-bit RGB or RGBA, non-interlaced PNG -> (width, height, rows of (r, g, b))."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    at, idat, width = 8, b"", 0
    while at < len(data):
        length, kind = struct.unpack(">I4s", data[at:at + 8])
        body = data[at + 8:at + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", body)
            assert depth == 8 and colour in (2, 6) and interlace == 0, f"unsupported PNG (depth {depth}, colour {colour})"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
        at += 12 + length
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append([tuple(line[x * channels:x * channels + 3]) for x in range(width)])
        prev = line
    return width, height, rows


def measures(path):
    w, h, rows = read_png(path)
    nonwhite = colours = bars = 0
    seen = set()
    for row in rows[::2]:
        for px in row[::2]:
            if min(px) < 245:
                nonwhite += 1
            seen.add((px[0] >> 3, px[1] >> 3, px[2] >> 3))
            if any(all(abs(px[k] - c[k]) <= 12 for k in range(3)) for c in BAR_COLOURS):
                bars += 1
    total = len(rows[::2]) * len(rows[0][::2])
    return {"size": (w, h), "nonwhite": nonwhite / total, "colours": len(seen), "bar_pixels": bars}


def looks_like_a_page(m):
    return m["nonwhite"] > 0.03 and m["colours"] > 40 and m["bar_pixels"] > 400


def screenshot(url, out, profile):
    subprocess.run(["/usr/bin/chromium", *CHROMIUM_FLAGS, f"--user-data-dir={profile}", "--window-size=1280,2400",
                    f"--screenshot={out}", url], check=True, capture_output=True, timeout=180)


def main():
    binary = sys.argv[1]
    if not os.path.exists("/usr/bin/chromium"):
        print("skipped: /usr/bin/chromium is not installed (make deps-optional)")
        return 77
    with tempfile.TemporaryDirectory() as d:
        m = os.path.join(d, "m.json")
        with open(m, "w") as f:
            json.dump(MANIFEST, f)
        db = os.path.join(d, "r.sqlite")
        subprocess.run([binary, "submit", m, "--db", db, "--quiet"], check=True, capture_output=True)
        out = os.path.join(d, "report")
        subprocess.run([binary, "report", "--db", db, "--out", out], check=True, capture_output=True)
        shot, blank_shot = os.path.join(d, "page.png"), os.path.join(d, "blank.png")
        blank = os.path.join(d, "blank.html")
        with open(blank, "w") as f:
            f.write("<!DOCTYPE html><html><body></body></html>")
        screenshot("file://" + os.path.join(out, "index.html"), shot, os.path.join(d, "profile"))
        screenshot("file://" + blank, blank_shot, os.path.join(d, "profile"))
        page, empty = measures(shot), measures(blank_shot)
        print(f"report screenshot {page['size']}: {page['nonwhite']:.1%} non-white, {page['colours']} colours, "
              f"{page['bar_pixels']} bar pixels sampled")
        print(f"blank page screenshot: {empty['nonwhite']:.1%} non-white, {empty['colours']} colours, {empty['bar_pixels']} bar pixels")
        ok = looks_like_a_page(page) and not looks_like_a_page(empty)
        if not ok and os.environ.get("CHROMASWEEP_KEEP_SHOT"):
            shutil.copy(shot, os.environ["CHROMASWEEP_KEEP_SHOT"])
        print("ok: the report renders as a page, the blank page does not" if ok else "FAIL: the report's screenshot looks blank")
        return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
