"""Small dense linear algebra for the filters' compiled kernels (a few states: plain loops, no BLAS)."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def mat_mul(a, b):
    """``a @ b``, shapes ``(m, k) @ (k, p)``."""
    m, k = a.shape
    p = b.shape[1]
    out = np.zeros((m, p))
    for i in range(m):
        for t in range(k):
            ait = a[i, t]
            if ait != 0.0:
                for j in range(p):
                    out[i, j] += ait * b[t, j]
    return out


@njit(cache=True)
def mat_mul_t(a, b):
    """``a @ b.T``, shapes ``(m, k) @ (p, k)ᵀ``."""
    m, k = a.shape
    p = b.shape[0]
    out = np.empty((m, p))
    for i in range(m):
        for j in range(p):
            acc = 0.0
            for t in range(k):
                acc += a[i, t] * b[j, t]
            out[i, j] = acc
    return out


@njit(cache=True)
def solve_into(a, b):
    """``a⁻¹ b`` by Gaussian elimination with partial pivoting, shapes ``(n, n)``, ``(n, p)``; ``b`` is
    overwritten and returned (``a`` is copied)."""
    n = a.shape[0]
    a = a.copy()
    p = b.shape[1]
    for c in range(n):
        pivot = c
        for r in range(c + 1, n):
            if abs(a[r, c]) > abs(a[pivot, c]):
                pivot = r
        if pivot != c:
            for j in range(n):
                a[c, j], a[pivot, j] = a[pivot, j], a[c, j]
            for j in range(p):
                b[c, j], b[pivot, j] = b[pivot, j], b[c, j]
        for r in range(c + 1, n):
            f = a[r, c] / a[c, c]
            if f != 0.0:
                for j in range(c, n):
                    a[r, j] -= f * a[c, j]
                for j in range(p):
                    b[r, j] -= f * b[c, j]
    for c in range(n - 1, -1, -1):
        for j in range(p):
            acc = b[c, j]
            for t in range(c + 1, n):
                acc -= a[c, t] * b[t, j]
            b[c, j] = acc / a[c, c]
    return b
