"""The filters' small matrix products and solves as plain loops, in a fixed order of operations.

The Kalman filters' matrices are at most ``3n × 3n`` (15 × 15 for five trailers). Through BLAS and LAPACK
(NumPy's ``@``, ``numpy.linalg.solve``) their products are summed in an order that depends on the
library's build and on the CPU it picks kernels for (OpenBLAS's ``DYNAMIC_ARCH``: SSE, AVX2, AVX-512),
which changes the last bit of a product; under sensor error that bit grows until a quantised reading
flips, and the noisy closed loop follows another path. Here every sum runs in index order, with no
fused multiply-add (Numba does not contract without ``fastmath``), so a product gives the same bits on
any x86-64 machine; at these sizes the loops are as fast as the library calls.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def mat_mul(a, b):
    """``a @ b``, shapes ``(m, k) @ (k, n)``."""
    m, k = a.shape
    n = b.shape[1]
    out = np.zeros((m, n))
    for i in range(m):
        for j in range(n):
            acc = 0.0
            for p in range(k):
                acc += a[i, p] * b[p, j]
            out[i, j] = acc
    return out


@njit(cache=True)
def mat_mul_t(a, b):
    """``a @ b.T``, shapes ``(m, k) @ (n, k).T`` (the same sums as :func:`mat_mul`, in the same order)."""
    return mat_mul(a, b.T)


@njit(cache=True)
def congruence(f, p):
    """``f @ p @ f.T`` (a covariance carried through ``f``), symmetric to the bit."""
    fp = mat_mul(f, p)
    out = mat_mul_t(fp, f)
    m = out.shape[0]
    for i in range(m):  # the two triangles summed in different orders differ in the last bit
        for j in range(i + 1, m):
            out[j, i] = out[i, j]
    return out


@njit(cache=True)
def mat_vec(a, v):
    """``a @ v``, shapes ``(m, k) @ (k,)``."""
    m, k = a.shape
    out = np.zeros(m)
    for i in range(m):
        acc = 0.0
        for p in range(k):
            acc += a[i, p] * v[p]
        out[i] = acc
    return out


@njit(cache=True)
def gain(s, pht):
    """The Kalman gain ``K = P Hᵀ S⁻¹`` from ``S`` (``(n, n)``, symmetric positive definite) and
    ``pht = P Hᵀ`` (``(m, n)``): ``K Sᵀ = P Hᵀ`` solved by Cholesky, row by row of ``K``."""
    n = s.shape[0]
    c = np.zeros((n, n))  # S = C Cᵀ, C lower triangular
    for j in range(n):
        acc = s[j, j]
        for p in range(j):
            acc -= c[j, p] * c[j, p]
        if not acc > 0.0:  # NaN or not positive definite: the filter has diverged
            return np.full(pht.shape, np.nan)
        c[j, j] = np.sqrt(acc)
        for i in range(j + 1, n):
            acc = s[i, j]
            for p in range(j):
                acc -= c[i, p] * c[j, p]
            c[i, j] = acc / c[j, j]
    m = pht.shape[0]
    k = np.empty((m, n))
    y = np.empty(n)
    for r in range(m):  # S kᵣ = (P Hᵀ)ᵣ for each row r of K (S symmetric): forward, then back
        for i in range(n):
            acc = pht[r, i]
            for p in range(i):
                acc -= c[i, p] * y[p]
            y[i] = acc / c[i, i]
        for i in range(n - 1, -1, -1):
            acc = y[i]
            for p in range(i + 1, n):
                acc -= c[p, i] * k[r, p]
            k[r, i] = acc / c[i, i]
    return k
