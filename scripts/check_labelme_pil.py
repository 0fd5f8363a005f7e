#!/usr/bin/env python3
"""Optional cross-check: LabelMe shapes rasterised by us against Pillow itself.

Usage: check_labelme_pil.py BUILD/annotations_rasterise [SEED [SCALE]]

labelme's shape_to_mask draws every shape with Pillow on a mode "L" image:
polygon -> ImageDraw.polygon(xy, outline=1, fill=1); rectangle ->
ImageDraw.rectangle(xy, outline=1, fill=1) of its two points; circle ->
ImageDraw.ellipse([cx - d, cy - d, cx + d, cy + d], outline=1, fill=1) with
d = math.sqrt((cx - px) ** 2 + (cy - py) ** 2). This script draws many random
shapes that way (float and integer vertices, concave, self-intersecting,
self-touching, repeated and collinear vertices, tiny and image-sized, on the
image border and beyond it) and the same shapes with
stages/annotations' pillow_shape_mask (through the test-only
annotations_rasterise), and compares every pixel. It also checks the claim
of labelme_json: Pillow fills exactly the box with the polygon and the
rectangle it writes for a box.
Prints the shapes compared and the mismatching pixels; exits 1 on any
mismatch, 77 (ctest's skip) when Pillow is not installed.
"""
import json
import math
import random
import subprocess
import sys


def pil_mask(Image, ImageDraw, shape, width, height):
    im = Image.new("L", (width, height), 0)
    draw = ImageDraw.Draw(im)
    xy = [tuple(p) for p in shape["points"]]
    if shape["type"] == "polygon":
        draw.polygon(xy=xy, outline=1, fill=1)
    elif shape["type"] == "rectangle":
        draw.rectangle(xy, outline=1, fill=1)
    else:
        (cx, cy), (px, py) = xy
        d = math.sqrt((cx - px) ** 2 + (cy - py) ** 2)
        draw.ellipse([cx - d, cy - d, cx + d, cy + d], outline=1, fill=1)
    return im.tobytes()


def coordinate(rng, limit, style):
    if style == "int":
        return rng.randint(0, limit)
    if style == "half":
        return rng.randint(0, 2 * limit) / 2
    if style == "near":  # just off an integer, either side
        return min(max(rng.randint(0, limit) + rng.choice([-1, 1]) * rng.choice([1e-7, 1e-4, 0.4999999, 0.5000001]), 0.0), float(limit))
    if style == "border":
        return rng.choice([0, limit, 0.0, float(limit), rng.uniform(0, limit)])
    return rng.uniform(0, limit)


def random_polygon(rng, width, height):
    kind = rng.choice(["free", "free", "int", "half", "near", "border", "small", "star", "box", "repeat", "collinear", "point", "outside",
                       "sliver", "spiral"])
    if kind in ("free", "int", "half", "near", "border"):
        n = rng.randint(3, 12)
        return kind, [[coordinate(rng, width, kind), coordinate(rng, height, kind)] for _ in range(n)]
    if kind == "small":
        x0, y0 = rng.uniform(0, max(width - 3, 0)), rng.uniform(0, max(height - 3, 0))
        return kind, [[x0 + rng.uniform(0, 3), y0 + rng.uniform(0, 3)] for _ in range(rng.randint(3, 6))]
    if kind == "star":
        cx, cy = rng.uniform(0, width), rng.uniform(0, height)
        n = rng.randint(3, 9)
        r1, r2 = rng.uniform(0.5, max(width, height) / 2), rng.uniform(0.2, max(width, height) / 4)
        pts = []
        for k in range(2 * n):
            a = math.pi * k / n + rng.uniform(-0.1, 0.1)
            r = r1 if k % 2 == 0 else r2
            pts.append([min(max(cx + r * math.cos(a), 0.0), width), min(max(cy + r * math.sin(a), 0.0), height)])
        return kind, pts
    if kind == "box":  # what labelme_json writes for a box, and random axis-aligned ones
        x0, y0 = rng.randint(0, width - 1), rng.randint(0, height - 1)
        x1, y1 = rng.randint(x0, width - 1), rng.randint(y0, height - 1)
        pts = [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
        return kind, pts if rng.random() < 0.5 else pts[::-1]
    if kind == "repeat":  # repeated vertices, the first repeated at the end, vertices on other edges
        pts = [[coordinate(rng, width, "free"), coordinate(rng, height, "int")] for _ in range(rng.randint(3, 7))]
        i = rng.randrange(len(pts))
        pts.insert(i, list(pts[i]))
        if rng.random() < 0.5:
            pts.append(list(pts[0]))
        if rng.random() < 0.5:  # a vertex on the segment between two others (self-touching)
            (ax, ay), (bx, by) = pts[0], pts[1]
            t = rng.choice([0.5, 0.25])
            pts.append([ax + t * (bx - ax), ay + t * (by - ay)])
        return kind, pts
    if kind == "collinear":
        ax, ay, bx, by = rng.uniform(0, width), rng.uniform(0, height), rng.uniform(0, width), rng.uniform(0, height)
        return kind, [[ax + t * (bx - ax), ay + t * (by - ay)] for t in sorted(rng.random() for _ in range(rng.randint(3, 5)))]
    if kind == "point":
        x, y = coordinate(rng, width, "free"), coordinate(rng, height, "free")
        return kind, [[x, y]] * rng.randint(3, 4)
    if kind == "outside":  # beyond the image, negative too: Pillow clips (labelme_mask rejects these first)
        return kind, [[rng.uniform(-width, 2 * width), rng.uniform(-height, 2 * height)] for _ in range(rng.randint(3, 8))]
    if kind == "sliver":
        x, y = rng.randint(0, width), rng.randint(0, height)
        return kind, [[x, y], [min(x + rng.choice([0, 1, 0.5]), width), coordinate(rng, height, "int")], [coordinate(rng, width, "int"), y]]
    # spiral: many vertices, long edges, crossing itself
    cx, cy = width / 2, height / 2
    pts = []
    for k in range(rng.randint(8, 30)):
        a, r = k * rng.uniform(0.5, 2.5), (k + 1) * min(width, height) / 60
        pts.append([min(max(cx + r * math.cos(a), 0.0), width), min(max(cy + r * math.sin(a), 0.0), height)])
    return kind, pts


def random_rectangle(rng, width, height):
    kind = rng.choice(["free", "int", "border", "reversed", "degenerate", "outside"])
    if kind == "outside":
        return kind, [[rng.uniform(-width, 2 * width), rng.uniform(-height, 2 * height)] for _ in range(2)]
    style = {"reversed": "free", "degenerate": "free"}.get(kind, kind)
    a = [coordinate(rng, width, style), coordinate(rng, height, style)]
    b = list(a) if kind == "degenerate" else [coordinate(rng, width, style), coordinate(rng, height, style)]
    if kind == "reversed":
        a, b = [max(a[0], b[0]), max(a[1], b[1])], [min(a[0], b[0]), min(a[1], b[1])]
    return kind, [a, b]


def random_circle(rng, width, height):
    kind = rng.choice(["free", "int", "tiny", "zero", "large", "border"])
    c = [coordinate(rng, width, "int" if kind == "int" else "free"), coordinate(rng, height, "int" if kind == "int" else "free")]
    if kind == "zero":
        return kind, [c, list(c)]
    if kind == "tiny":
        return kind, [c, [c[0] + rng.uniform(-1, 1), c[1] + rng.uniform(-1, 1)]]
    if kind == "large":
        return kind, [c, [c[0] + rng.uniform(-2, 2) * width, c[1] + rng.uniform(-2, 2) * height]]
    if kind == "border":
        return kind, [[coordinate(rng, width, "border"), coordinate(rng, height, "border")],
                      [coordinate(rng, width, "border"), coordinate(rng, height, "border")]]
    style = "int" if kind == "int" else "free"
    return kind, [c, [coordinate(rng, width, style), coordinate(rng, height, style)]]


def main():
    if len(sys.argv) not in (2, 3, 4):
        raise SystemExit(__doc__)
    try:
        from PIL import Image, ImageDraw, __version__ as pil_version
    except ImportError:
        print("skip: Pillow (python3-pil) not installed")
        return 77
    rasterise = sys.argv[1]
    seed = int(sys.argv[2]) if len(sys.argv) > 2 else 20240611
    scale = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
    rng = random.Random(seed)
    sizes = [(1, 1), (2, 3), (7, 5), (16, 16), (33, 21), (64, 48), (160, 120), (301, 199)]
    per_size = {(1, 1): 300, (2, 3): 600, (7, 5): 2000, (16, 16): 3000, (33, 21): 3000, (64, 48): 3000, (160, 120): 1500, (301, 199): 600}
    compared, bad_shapes, bad_pixels = {}, {}, {}
    shown = 0
    for width, height in sizes:
        shapes = []
        for _ in range(int(per_size[(width, height)] * scale)):
            t = rng.choices(["polygon", "rectangle", "circle"], weights=[6, 2, 2])[0]
            kind, pts = {"polygon": random_polygon, "rectangle": random_rectangle, "circle": random_circle}[t](rng, width, height)
            shapes.append({"type": t, "kind": kind, "points": pts})
        run = subprocess.run([rasterise], input=json.dumps({"width": width, "height": height, "shapes": shapes}).encode(),
                             capture_output=True, check=False)
        if run.returncode != 0:
            print(f"FAIL: {rasterise} exited {run.returncode}: {run.stderr.decode().strip()}")
            return 1
        n = width * height
        if len(run.stdout) != n * len(shapes):
            print(f"FAIL: {rasterise} wrote {len(run.stdout)} bytes, expected {n * len(shapes)}")
            return 1
        for i, s in enumerate(shapes):
            ours = run.stdout[i * n:(i + 1) * n]
            theirs = pil_mask(Image, ImageDraw, s, width, height)
            key = f"{s['type']}/{s['kind']}"
            compared[key] = compared.get(key, 0) + 1
            if ours != theirs:
                diff = sum(1 for a, b in zip(ours, theirs) if a != b)
                bad_shapes[key] = bad_shapes.get(key, 0) + 1
                bad_pixels[key] = bad_pixels.get(key, 0) + diff
                if shown < 5:
                    shown += 1
                    print(f"mismatch: {width}x{height} {key} {json.dumps(s['points'])}: {diff} pixel(s)")
                    for y in range(height if height <= 40 and width <= 80 else 0):
                        row_o = "".join(str(v) for v in ours[y * width:(y + 1) * width])
                        row_t = "".join(str(v) for v in theirs[y * width:(y + 1) * width])
                        print(f"  ours {row_o}  pillow {row_t}{'  <' if row_o != row_t else ''}")

    # labelme_json's shapes for a box: Pillow alone must fill exactly the box.
    box_checked = box_bad = 0
    for _ in range(2000):
        width, height = rng.randint(1, 40), rng.randint(1, 40)
        x, y = rng.randint(0, width - 1), rng.randint(0, height - 1)
        w, h = rng.randint(1, width - x), rng.randint(1, height - y)
        x1, y1 = x + w - 1, y + h - 1
        expected = bytes(1 if x <= c < x + w and y <= r < y + h else 0 for r in range(height) for c in range(width))
        for s in ({"type": "polygon", "points": [[x, y], [x1, y], [x1, y1], [x, y1]]},
                  {"type": "rectangle", "points": [[x, y], [x1, y1]]}):
            s["points"] = [[float(a), float(b)] for a, b in s["points"]]
            box_checked += 1
            if pil_mask(Image, ImageDraw, s, width, height) != expected:
                box_bad += 1

    total = sum(compared.values())
    print(f"Pillow {pil_version}: compared {total} shapes ({', '.join(f'{k} {v}' for k, v in sorted(compared.items()))})")
    print(f"mismatching shapes: {sum(bad_shapes.values())}, mismatching pixels: {sum(bad_pixels.values())}")
    for k in sorted(bad_shapes):
        print(f"  {k}: {bad_shapes[k]} shape(s), {bad_pixels[k]} pixel(s)")
    print(f"labelme_json box shapes: {box_checked} checked, {box_bad} not exactly the box")
    failed = bool(bad_shapes) or box_bad > 0
    print("FAIL" if failed else "OK: every pixel agrees")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
