"""Aitken relaxation of the quasi-direct coupling (Numerics.coupling_relax = "aitken").

The coupling iteration is a fixed point d = G(d) of the solid displacement d that moves the mesh:
the fluid-structure Newton on the mesh of d gives the solid's u_s = G(d).  Plain block Gauss-Seidel
takes d_{k+1} = G(d_k); it converges when the fluid's load depends weakly on the geometry, and at
large beta (the lubrication pressure ~ h^-3) its contraction factor passes 1 (measured ~1.1 per
iteration at beta = 0.3 in the suction phase: the coupling residual grows).  Aitken's dynamic
relaxation (Irons & Tuck 1969; Kuettler & Wall 2008) takes d_{k+1} = d_k + w_k r_k, r_k = G(d_k) - d_k,
    w_k = -w_{k-1} r_{k-1} . (r_k - r_{k-1}) / |r_k - r_{k-1}|^2,
w_1 = 1 (the first iteration is the plain one), |w_k| clipped to [W_MIN, W_MAX].  The converged
state is the same fixed point (r = 0); only the path differs.
"""
from __future__ import annotations

import numpy as np

__all__ = ["Aitken"]

W_MIN, W_MAX = 0.05, 1.0


class Aitken:
    """Relaxes the mesh's Dirichlet data (the solid displacement) on the dofs `rows`."""

    def __init__(self, rows):
        self.rows = np.asarray(rows, dtype=np.intc)
        self.reset()

    def reset(self) -> None:
        """A new step: the next iteration is the plain one."""
        self.r_prev, self.w = None, 1.0

    def relax(self, target, current) -> float:
        """target <- current + w (target - current) on the rows (target: u_s = G(d), current: d, the
        solid part of the mesh now); returns w."""
        x = target.vector()
        g = x.get_local()
        d = current.vector().get_local()[self.rows]
        r = g[self.rows] - d
        if self.r_prev is not None:
            dr = r - self.r_prev
            den = float(dr @ dr)
            if den > 0.0:
                w = -self.w * float(self.r_prev @ dr) / den
                self.w = float(np.sign(w) or 1.0) * min(max(abs(w), W_MIN), W_MAX)
        self.r_prev = r
        g[self.rows] = d + self.w * r
        x.set_local(g)
        x.apply("insert")
        return self.w
