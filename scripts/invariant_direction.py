#!/usr/bin/env python3
"""The illuminant-invariant direction of the LogInv space (stages/colour/beyond.hpp).

White under Planckian light from 2500 K to 10000 K, every 100 K: the locus's
chromaticity by Kim et al.'s cubic fit (2002), to XYZ with Y = 1, to linear
sRGB through the inverse of the study's 6-digit sRGB matrix, to the
log-chromaticity point (ln R/G, ln B/G). The points lie close to a line (the
direction Planckian light moves a colour); the invariant is the projection
on its normal. Prints the principal direction, the normal's angle (the
constant kInvariantAngleDegrees), and how far the locus strays from the line.
"""
import numpy as np

M = np.array([[0.412453, 0.357580, 0.180423], [0.212671, 0.715160, 0.072169], [0.019334, 0.119193, 0.950227]])


def planckian_xy(t):
    if t <= 4000:
        x = -0.2661239e9 / t**3 - 0.2343589e6 / t**2 + 0.8776956e3 / t + 0.179910
    else:
        x = -3.0258469e9 / t**3 + 2.1070379e6 / t**2 + 0.2226347e3 / t + 0.240390
    if t <= 2222:
        y = -1.1063814 * x**3 - 1.34811020 * x**2 + 2.18555832 * x - 0.20219683
    elif t <= 4000:
        y = -0.9549476 * x**3 - 1.37418593 * x**2 + 2.09137015 * x - 0.16748867
    else:
        y = 3.0817580 * x**3 - 5.87338670 * x**2 + 3.75112997 * x - 0.37001483
    return x, y


def main():
    points = []
    for t in range(2500, 10001, 100):
        x, y = planckian_xy(t)
        rgb = np.linalg.solve(M, np.array([x / y, 1.0, (1 - x - y) / y]))
        assert (rgb > 0).all(), (t, rgb)
        points.append([np.log(rgb[0] / rgb[1]), np.log(rgb[2] / rgb[1])])
    p = np.array(points)
    _, s, vt = np.linalg.svd(p - p.mean(0))
    e = vt[0]
    u = np.array([-e[1], e[0]])
    if u[0] < 0:
        u = -u
    print(f"illuminant direction {np.degrees(np.arctan2(e[1], e[0])) % 180:.14f} degrees")
    print(f"invariant direction  {np.degrees(np.arctan2(u[1], u[0])):.14f} degrees")
    inv, along = p @ u, p @ e
    print(f"locus spread: {inv.max() - inv.min():.4f} across, {along.max() - along.min():.4f} along")


if __name__ == "__main__":
    main()
