#!/usr/bin/env python3
"""Fits the odd polynomial behind fast_atan in stages/colour/fastmath.hpp.

atan(t) ~ t * sum_k c_k t^(2k) on [0, 1], by iteratively reweighted least
squares on Chebyshev nodes (an approximation of the minimax fit). Prints, for
each degree, the max error in double and in float evaluation, and the
coefficients. chromasweep uses the 7-term fit (float error about 3.3e-7 rad,
inside the kernel's 1.6e-6 rad budget, and two multiply-adds cheaper than 9).
Needs numpy (Debian python3-numpy); run with /usr/bin/python3.
"""
import numpy as np
for deg in (7,8,9):
    # Chebyshev nodes in t
    n=4000
    t=np.cos(np.pi*(np.arange(n)+0.5)/n)*0.5+0.5
    u=t*t
    A=np.vstack([t*u**k for k in range(deg)]).T
    y=np.arctan(t)
    w=np.ones(n)
    for it in range(60):
        c,*_=np.linalg.lstsq(A*w[:,None], y*w, rcond=None)
        e=A@c-y
        w=w*(1+ 0.5*np.abs(e)/np.abs(e).max())
        w/=w.mean()
    tt=np.linspace(0,1,200001); uu=tt*tt
    err=np.abs(sum(c[k]*tt*uu**k for k in range(deg))-np.arctan(tt)).max()
    # float32 evaluation
    c32=c.astype(np.float32); t32=tt.astype(np.float32); u32=t32*t32
    p=np.float32(0)
    for k in reversed(range(deg)): p=p*u32+c32[k]
    e32=np.abs(p.astype(np.float64)*t32-np.arctan(t32.astype(np.float64))).max()
    print(deg, err, e32, repr(list(map(float,c))))
