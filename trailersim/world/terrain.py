"""Height fields: uneven ground from an ISO 8608 roughness class, or heights read from a ``.npy`` file.

ISO 8608 classes a road's roughness by the displacement power spectral density of a profile along it,
``G_d(n) = G_d(n0) (n / n0)^(−w)`` with ``n0 = 0.1`` cycles/m and waviness ``w = 2``; class A (very
good) to H (very poor) have ``G_d(n0) = 16 · 4^k · 10⁻⁶ m³`` (k = 0 for A). A floor is two-dimensional:
the generator draws an isotropic Gaussian field whose spectrum falls as ``|k|⁻³``, the 2-D spectrum whose
every straight profile has the 1-D spectrum ``∝ n⁻²``, over the wavelengths the grid holds (its size down
to twice its spacing), scaled so that the profiles along x have the class's ``G_d(n0)`` (measured on the
drawn field, over the band's inner octaves).
"""

from __future__ import annotations

import hashlib
import math
from pathlib import Path

import numpy as np

from trailersim.world.records import HeightField

N0 = 0.1  # [cycles/m] ISO 8608's reference spatial frequency
ISO_8608_GD = {c: 16e-6 * 4**k for k, c in enumerate("ABCDEFGH")}  # [m³] G_d(n0) of each class (mean)
MAX_CELLS = 1_000_000  # grid points of a height field: memory and MuJoCo's build time stay bounded


def profile_std_m(roughness: str, n_low: float, n_high: float) -> float:
    """The std [m] of a profile of class ``roughness`` over spatial frequencies ``n_low..n_high``
    [cycles/m]: ``sqrt(∫ G_d(n) dn) = sqrt(G_d(n0) n0² (1/n_low − 1/n_high))``."""
    return math.sqrt(ISO_8608_GD[roughness] * N0**2 * (1.0 / n_low - 1.0 / n_high))


def grid_shape(size: tuple[float, float], resolution_m: float) -> tuple[int, int]:
    """``(rows, cols)`` of a grid of ``size = (sx, sy)`` [m] at ``resolution_m``."""
    return round(size[1] / resolution_m) + 1, round(size[0] / resolution_m) + 1


def iso8608_heights(
    size: tuple[float, float], resolution_m: float, roughness: str, rng: np.random.Generator
) -> np.ndarray:
    """Heights [m] of class ``roughness`` on a grid of ``size`` [m], shape ``(rows, cols)``, minimum 0."""
    rows, cols = grid_shape(size, resolution_m)
    fx = np.fft.rfftfreq(cols, d=resolution_m)
    fy = np.fft.fftfreq(rows, d=resolution_m)
    k = np.hypot(fx[None, :], fy[:, None])  # [cycles/m]
    n_low, n_high = 1.0 / max(size), 0.5 / resolution_m
    band = (k >= n_low) & (k <= n_high)
    amplitude = np.zeros_like(k)
    amplitude[band] = k[band] ** -1.5  # a |k|⁻³ power spectrum
    noise = np.fft.rfft2(rng.standard_normal((rows, cols)))
    field = np.fft.irfft2(noise * amplitude, s=(rows, cols))
    # the level: the profiles along x (the rows) hold the class's G_d over the band's inner octaves (a cut
    # of a 2-D band-limited field also holds variance below the band, so its variance is no measure)
    x = field - field.mean(axis=1, keepdims=True)
    psd = (np.abs(np.fft.rfft(x, axis=1)) ** 2).mean(axis=0) * 2 * resolution_m / cols  # one-sided [m³]
    n = np.fft.rfftfreq(cols, d=resolution_m)
    inner = (n >= 4 * n_low) & (n <= n_high / 2)
    level = np.mean(psd[inner] * (n[inner] / N0) ** 2)
    field *= math.sqrt(ISO_8608_GD[roughness] / level)
    return field - field.min()


def load_heights(path: Path) -> np.ndarray:
    """A file's heights [m], shape ``(rows, cols)``, as float64 (the loader checks shape and values)."""
    return np.load(path, allow_pickle=False)


def heightfield(
    heights: np.ndarray, center: tuple[float, float], resolution_m: float, source: str
) -> HeightField:
    """The record of a grid of heights (lowered so that its minimum is the floor's level)."""
    heights = np.ascontiguousarray(heights, dtype=float)
    heights = heights - heights.min()
    digest = hashlib.sha256(heights.tobytes() + repr(heights.shape).encode()).hexdigest()
    return HeightField(
        center=center, resolution_m=resolution_m, heights=heights, source=source, digest=digest
    )
