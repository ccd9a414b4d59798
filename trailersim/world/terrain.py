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
from numpy.lib import format as npy_format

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


MAX_SPAN_M = 5.0  # [m] between a height field's lowest and highest point
NPY_MAGIC = b"\x93NUMPY"


class HeightsError(ValueError):
    """A heights file that cannot be used: the message says what was expected of it."""


def _kind_of(path: Path) -> str:
    """What a path that is no regular file is, in words."""
    import stat

    try:
        mode = path.stat().st_mode
    except OSError:
        return f"a .npy file of heights [m] (no such file {path})"
    for test, what in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a pipe"), (stat.S_ISCHR, "a device")):
        if test(mode):
            return f"a .npy file of heights [m] ({path} is {what})"
    return f"a .npy file of heights [m] ({path} is no regular file)"


def load_heights(path: Path) -> np.ndarray:
    """A ``.npy`` file's heights [m], shape ``(rows, cols)``, as float64, checked before and after reading:
    a regular file (not a folder, pipe or device), a plain ``.npy`` array (not an ``.npz`` archive, no
    pickles), its declared shape read first (2-D, at least 2 x 2, at most :data:`MAX_CELLS`), a float or
    integer type, finite values within :data:`MAX_SPAN_M` of each other (measured in float64, so no
    integer type wraps).

    Raises:
        HeightsError: the file is not such an array (the message says what it is).
    """
    path = Path(path)
    if not path.is_file():
        raise HeightsError(_kind_of(path))
    try:
        with path.open("rb") as fh:
            if fh.read(len(NPY_MAGIC)) != NPY_MAGIC:
                raise HeightsError(
                    f"a .npy file of heights [m] ({path.name} is not one: an .npz archive or another format)"
                )
            fh.seek(0)
            version = npy_format.read_magic(fh)
            readers = {(1, 0): npy_format.read_array_header_1_0, (2, 0): npy_format.read_array_header_2_0}
            if version not in readers:
                raise HeightsError(f"a .npy file of format 1.0 or 2.0, got {version[0]}.{version[1]}")
            shape, _fortran, dtype = readers[version](fh)
            if len(shape) != 2 or min(shape) < 2:
                raise HeightsError(
                    f"a 2-D array of heights [m], at least 2 x 2, got shape {shape} of {dtype}"
                )
            if shape[0] * shape[1] > MAX_CELLS:
                raise HeightsError(f"at most {MAX_CELLS:.0e} heights, got {shape[0]} x {shape[1]}")
            if dtype.kind not in "fiu" or dtype.hasobject:
                raise HeightsError(f"heights of a float or integer type, got {dtype}")
            fh.seek(0)
            raw = np.load(fh, allow_pickle=False)
    except HeightsError:
        raise
    except (OSError, ValueError, EOFError) as err:
        raise HeightsError(f"a .npy file of heights [m] ({type(err).__name__}: {err})") from None
    with np.errstate(all="ignore"):
        heights = raw.astype(np.float64)
    if not np.all(np.isfinite(heights)):
        raise HeightsError("finite heights (the file holds NaN or infinity)")
    span = float(heights.max() - heights.min())
    if span > MAX_SPAN_M:
        raise HeightsError(f"heights within {MAX_SPAN_M:g} m of each other (the file's span {span:.3g} m)")
    return heights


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
