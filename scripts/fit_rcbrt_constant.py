#!/usr/bin/env python3
"""Finds the magic constant of fast cbrt in stages/colour/fastmath.hpp.

The first guess of x^(-1/3) is the float with bits C - bits(x)/3; this scans C
for the smallest worst-case relative error over one period of the exponent
pattern (x in [1, 8)). Prints C and its error (0x54a232a0: 3.4 %).
Needs numpy; run with /usr/bin/python3.
"""
import numpy as np
x=np.linspace(1,8,200001).astype(np.float32)  # one full period of the exponent pattern (x in [1,8))
bits=x.view(np.uint32)
def err(m):
    y=(np.uint32(m)-bits//np.uint32(3)).view(np.float32).astype(np.float64)
    return np.abs(y*np.cbrt(x.astype(np.float64))-1).max()
best=min(range(0x54a00000,0x54b00000,0x1000),key=err)
best=min(range(best-0x1000,best+0x1000,0x10),key=err)
print(hex(best),err(best))
