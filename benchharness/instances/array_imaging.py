"""The seed paper's array-imaging geometry: single-frequency Born data from point scatterers.

Section 3 of the seed paper (Moscoso, Novikov, Papanicolaou, Ryzhik). All lengths are
in wavelengths, so the wavenumber is ``kappa = 2 pi``.

Geometry
--------
A linear array of ``n_transducers`` (N) elements ``spacing`` apart lies on the
cross-range axis at range 0, centred at cross-range 0: element ``p = 0..N-1`` sits at
``x_p = ((p - (N-1)/2) * spacing, 0)``. The image window (IW) is a ``grid x grid`` mesh
of spacing ``h`` centred at ``(0, distance)``: pixel ``(i, j)`` (``i`` the range index,
``j`` the cross-range index, both ``0..grid-1``) sits at

    y_ij = ((j - (grid-1)/2) * h,  distance + (i - (grid-1)/2) * h)     (cross-range, range).

Pixels are ordered row-major in ``(range index, cross-range index)``: column ``i*grid + j``
of A is pixel ``(i, j)``; :func:`image` reshapes a vector into the ``grid x grid`` image
(rows = range, columns = cross-range) and :func:`pixel_coordinates` gives the positions.

The model
---------
The free-space Green's function is the paper's eq. (greenfunc), used as printed even
though the experiments are 2-D (the 2-D Hankel function is not what the paper uses):

    G0(x, y) = exp(-i kappa |x - y|) / (4 pi |x - y|).

One element ``x_s`` illuminates (the paper: "single illumination by the central element").
For even N there are two central elements; we take ``s = N // 2`` (0-based), the one at
cross-range ``+spacing/2``; for odd N it is the exact centre. Under the Born
approximation, column ``j`` of A is

    A[:, j] = G0(y_j, x_s) * (G0(x_1, y_j), ..., G0(x_N, y_j))^T,

and the data are ``b = A rho`` for the reflectivity vector ``rho`` (real, ``rho_j > 0``
on the scatterers, 0 elsewhere; A is complex).

A is **not** rescaled by default: its entries are below 1e-6 and ``||A||_2`` is about
3e-5 at the default geometry, exactly as the paper's model gives; the algorithms scale
internally. ``normalize=True`` divides every column by its norm (then ``x_true`` is still
the reflectivity vector and ``b`` is the data of the rescaled model).

A is numerically rank-deficient: at the defaults about 59 of its 100 singular values
exceed ``1e-8 * s_max`` (63 exceed 1e-10), at ``h = 0.5`` about 37 (41). The single
frequency resolves cross-range to about ``lambda L / a = 1.2`` but range only to several
wavelengths: at h = 1 the normalized columns of two pixels one row apart correlate at
0.99, six rows apart still at 0.65, while one column apart at 0.26. Scatterers in the
same column must be far apart in range.

Grid spacing
------------
The paper gives the 41 x 41 grid and L = 120, a = 100, but not the mesh size. We use
``h = 1`` wavelength by default: it is of the order of the array's cross-range
resolution ``lambda L / a = 1.2``, so neighbouring pixels are distinguishable in
cross-range and the 41-pixel window (40 wavelengths) sits well inside the array's
illuminated region.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..problem import Problem
from ._common import assemble, streams

__all__ = ["NAME", "PRESETS", "KAPPA", "make", "green", "image", "pixel_coordinates",
           "source_element"]

NAME = "array_imaging"

#: Wavenumber in units of 1/wavelength.
KAPPA = 2.0 * math.pi

#: The three noiseless configurations of the paper's Fig. 1, left to right, as
#: ``(range offset, cross-range offset, reflectivity)`` in pixels from the centre pixel
#: ``((grid-1)/2, (grid-1)/2)`` (so all three fit any grid of at least 23 points). The paper
#: shows them only as images; these are ours: few scatterers, well separated (distinct
#: cross-range columns at least 3 pixels apart, or 10 pixels apart in range), positive
#: distinct reflectivities. ``fig1_four`` is the "top right image of Fig. 1", the one the
#: paper uses again in Figs. 3 and 4 (and our default). At the default geometry each is
#: the unique BP solution of its noiseless data, by a thin margin (largest complex dual
#: certificate margins about 0.019, 0.014, 0.016); at h = 0.5 only ``fig1_four`` still is.
PRESETS: dict[str, tuple[tuple[int, int, float], ...]] = {
    "fig1_three": (
        (-8, -6, 1.0),
        (0, 4, 1.5),
        (7, -1, 2.0),
    ),
    "fig1_six": (
        (-10, -11, 1.0),
        (-9, 3, 1.8),
        (-2, -4, 1.3),
        (2, 9, 2.4),
        (8, -8, 1.6),
        (11, 0, 2.0),
    ),
    "fig1_four": (
        (-7, -8, 1.2),
        (-5, 6, 2.0),
        (4, -2, 1.5),
        (9, 10, 1.0),
    ),
}

_DEFAULT_PRESET = "fig1_four"


def green(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The free-space Green's function ``G0(x, y) = exp(-i kappa r) / (4 pi r)``, ``r = |x - y|``.

    Parameters
    ----------
    x, y : array_like of shape (..., 2)
        Points (cross-range, range) in wavelengths; broadcast against each other.

    Returns
    -------
    ndarray of complex128, the broadcast shape without the last axis.
    """
    diff = np.asarray(x, dtype=float) - np.asarray(y, dtype=float)
    r = np.sqrt(np.sum(diff * diff, axis=-1))
    return np.exp(-1j * KAPPA * r) / (4.0 * math.pi * r)


def source_element(n_transducers: int) -> int:
    """The illuminating element's 0-based index: ``N // 2`` (for even N, the right one)."""
    return n_transducers // 2


def _array_positions(n_transducers: int, spacing: float) -> np.ndarray:
    p = np.arange(n_transducers, dtype=float)
    return np.stack([(p - (n_transducers - 1) / 2.0) * spacing, np.zeros(n_transducers)], axis=1)


def _axes(grid: int, h: float, distance: float) -> tuple[np.ndarray, np.ndarray]:
    """Range and cross-range coordinates of the pixel rows and columns."""
    offsets = (np.arange(grid, dtype=float) - (grid - 1) / 2.0) * h
    return distance + offsets, offsets


def pixel_coordinates(problem: Problem) -> np.ndarray:
    """Positions ``(cross-range, range)`` of all pixels, shape ``(grid*grid, 2)``, row-major."""
    meta = problem.meta
    rng_axis = np.asarray(meta["range_coords"], dtype=float)
    cross_axis = np.asarray(meta["cross_range_coords"], dtype=float)
    R, C = np.meshgrid(rng_axis, cross_axis, indexing="ij")
    return np.stack([C.ravel(), R.ravel()], axis=1)


def image(problem: Problem, x: np.ndarray) -> np.ndarray:
    """Reshape a pixel vector into the ``grid x grid`` image (rows: range, columns: cross-range)."""
    grid = int(problem.meta["params"]["grid"])
    x = np.asarray(x)
    if x.shape != (grid * grid,):
        raise InvalidParameter(f"x must have shape ({grid * grid},) for a {grid}x{grid} image, "
                               f"got {x.shape}")
    return x.reshape(grid, grid)


def _check_geometry(n_transducers: int, spacing: float, distance: float, grid: int,
                    h: float) -> None:
    for name, count in (("n_transducers", n_transducers), ("grid", grid)):
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 2:
            raise InvalidParameter(f"{name} must be an integer >= 2, got {count!r}")
    for name, length in (("spacing", spacing), ("distance", distance), ("h", h)):
        if isinstance(length, bool) or not isinstance(length, (int, float)) or not (
            math.isfinite(length) and length > 0
        ):
            raise InvalidParameter(
                f"{name} must be a positive length in wavelengths, got {length!r}"
            )
    nearest = distance - (grid - 1) / 2.0 * h
    if nearest <= 0:
        raise InvalidParameter(
            f"the image window reaches the array: its nearest row is at range {nearest:g} "
            f"(distance={distance:g}, grid={grid}, h={h:g}); need distance > (grid-1)*h/2"
        )
    if n_transducers >= grid * grid:
        raise InvalidParameter(
            f"need fewer transducers than pixels (m < n), got n_transducers={n_transducers}, "
            f"grid={grid} ({grid * grid} pixels)"
        )


def _explicit(scatterers: Any, grid: int) -> list[tuple[int, int, float]]:
    try:
        items = [tuple(s) for s in scatterers]
    except TypeError:
        raise InvalidParameter(
            "scatterers must be a list of (range index, cross-range index, reflectivity)"
        ) from None
    if not items:
        raise InvalidParameter("scatterers is empty: give at least one (row, col, reflectivity)")
    out: list[tuple[int, int, float]] = []
    for s in items:
        if len(s) != 3:
            raise InvalidParameter(
                f"scatterer {s!r} must be (range index, cross-range index, reflectivity)"
            )
        i, j, rho = s
        for name, v in (("range index", i), ("cross-range index", j)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < grid:
                raise InvalidParameter(
                    f"scatterer {s!r}: {name} must be an integer in 0..{grid - 1}, got {v!r}"
                )
        if isinstance(rho, bool) or not isinstance(rho, (int, float, np.floating, np.integer)) \
                or not (math.isfinite(rho) and rho > 0):
            raise InvalidParameter(
                f"scatterer {s!r}: reflectivity must be a positive real number, got {rho!r}"
            )
        out.append((int(i), int(j), float(rho)))
    pixels = [(i, j) for i, j, _ in out]
    if len(set(pixels)) != len(pixels):
        raise InvalidParameter(f"scatterers share a grid point: {pixels}")
    return out


def _preset(name: str, grid: int) -> list[tuple[int, int, float]]:
    c = (grid - 1) // 2
    out = [(c + di, c + dj, rho) for di, dj, rho in PRESETS[name]]
    if any(not (0 <= i < grid and 0 <= j < grid) for i, j, _ in out):
        reach = max(max(abs(di), abs(dj)) for di, dj, _ in PRESETS[name])
        raise InvalidParameter(
            f"preset {name!r} reaches {reach} pixels from the centre and needs "
            f"grid >= {2 * reach + 1}, got grid={grid}"
        )
    return out


def _check_random(count: Any, reflectivity: Any, min_separation: Any) -> tuple[float, float]:
    """Validate the random-configuration parameters; the reflectivity range as floats."""
    if count is not None and (
        isinstance(count, bool) or not isinstance(count, (int, np.integer)) or count < 1
    ):
        raise InvalidParameter(f"n_scatterers must be a positive integer, got {count!r}")
    try:
        lo, hi = (float(v) for v in reflectivity)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"reflectivity must be a range (low, high), got {reflectivity!r}"
        ) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise InvalidParameter(f"reflectivity range needs 0 < low <= high, got {reflectivity!r}")
    if not isinstance(min_separation, (int, float)) or isinstance(min_separation, bool) \
            or not (math.isfinite(min_separation) and min_separation >= 1):
        raise InvalidParameter(
            f"min_separation must be >= 1 (grid points), got {min_separation!r}"
        )
    return lo, hi


def _random(rng: np.random.Generator, count: int, lo: float, hi: float, min_separation: float,
            grid: int) -> list[tuple[int, int, float]]:
    # Greedy placement over a random order of all pixels: bounded work, deterministic in
    # the seed. Greedy can miss a very tight packing that exists; the error says so.
    order = rng.permutation(grid * grid)
    chosen: list[tuple[int, int]] = []
    for flat in order:
        i, j = divmod(int(flat), grid)
        if all((i - a) ** 2 + (j - b) ** 2 >= min_separation**2 for a, b in chosen):
            chosen.append((i, j))
            if len(chosen) == count:
                break
    if len(chosen) < count:
        raise InvalidParameter(
            f"could not place {count} scatterers at least {min_separation:g} grid points "
            f"apart on a {grid}x{grid} grid (a greedy placement fitted {len(chosen)}); lower "
            "min_separation or n_scatterers"
        )
    rho = rng.uniform(lo, hi, size=count)
    return [(i, j, float(r)) for (i, j), r in zip(chosen, rho, strict=True)]


def _matrix(n_transducers: int, spacing: float, distance: float, grid: int, h: float
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A (N x grid^2), the array positions, and the range / cross-range axes."""
    xa = _array_positions(n_transducers, spacing)
    rng_axis, cross_axis = _axes(grid, h, distance)
    R, C = np.meshgrid(rng_axis, cross_axis, indexing="ij")
    pixels = np.stack([C.ravel(), R.ravel()], axis=1)
    g0 = green(xa[:, None, :], pixels[None, :, :])  # g0[p, j] = G0(x_p, y_j)
    # Reciprocity: G0(y_j, x_s) = G0(x_s, y_j), i.e. row s of g0.
    A = g0 * g0[source_element(n_transducers)][None, :]
    return A, xa, rng_axis, cross_axis


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    n_transducers: int = 100,
    spacing: float = 1.0,
    distance: float = 120.0,
    grid: int = 41,
    h: float = 1.0,
    preset: str = _DEFAULT_PRESET,
    scatterers: Sequence[Sequence[float]] | None = None,
    n_scatterers: int | None = None,
    reflectivity: Sequence[float] = (1.0, 3.0),
    min_separation: float = 5.0,
    normalize: bool = False,
) -> Problem:
    """Array imaging (paper section 3): N transducers, a grid x grid image window, Born data.

    Parameters
    ----------
    n_transducers : int
        Array elements N (the rows m of A).
    spacing : float
        Distance between neighbouring elements, in wavelengths (the paper: 1).
    distance : float
        Range L of the image window's centre from the array (the paper: 120).
    grid : int
        Pixels per side of the image window (the paper: 41, so n = 1681).
    h : float
        Pixel spacing in wavelengths (not given in the paper; see the module notes).
    preset : str
        One of :data:`PRESETS`; used when neither ``scatterers`` nor ``n_scatterers``
        is given.
    scatterers : list of (range index, cross-range index, reflectivity), optional
        An explicit configuration on distinct pixels; reflectivities positive.
    n_scatterers : int, optional
        Draw this many scatterers at random (signal stream of ``seed``) on pixels at
        least ``min_separation`` grid points apart (Euclidean), with reflectivities
        uniform in ``reflectivity = (low, high)``.
    normalize : bool
        Rescale every column of A to unit norm (off by default: the paper's raw model).
    """
    _check_geometry(n_transducers, spacing, distance, grid, h)
    if not isinstance(normalize, bool):
        raise InvalidParameter(f"normalize must be true or false, got {normalize!r}")
    lo, hi = _check_random(n_scatterers, reflectivity, min_separation)
    if preset not in PRESETS:  # checked even when scatterers are given: a typo is an error
        raise InvalidParameter(f"unknown preset {preset!r}; presets: {', '.join(PRESETS)}")
    _, rng_x, rng_e = streams(seed)
    if scatterers is not None and n_scatterers is not None:
        raise InvalidParameter("give either scatterers or n_scatterers, not both")
    if scatterers is not None:
        config, source = _explicit(scatterers, grid), "explicit"
    elif n_scatterers is not None:
        config = _random(rng_x, n_scatterers, lo, hi, min_separation, grid)
        source = "random"
    else:
        config, source = _preset(preset, grid), f"preset:{preset}"

    A, xa, rng_axis, cross_axis = _matrix(n_transducers, spacing, distance, grid, h)
    if normalize:
        A /= np.linalg.norm(A, axis=0)
    x = np.zeros(grid * grid)
    support = [i * grid + j for i, j, _ in config]
    x[support] = [rho for _, _, rho in config]

    s = source_element(n_transducers)
    params = dict(
        n_transducers=int(n_transducers), spacing=float(spacing), distance=float(distance),
        grid=int(grid), h=float(h), preset=preset if source.startswith("preset") else None,
        scatterers=None if scatterers is None else [list(c) for c in config],
        n_scatterers=None if n_scatterers is None else int(n_scatterers),
        reflectivity=[lo, hi], min_separation=float(min_separation),
        normalize=normalize,
    )
    meta = dict(
        family=NAME, params=params, seed=int(seed),
        configuration=source,
        scatterers=[[i, j, rho] for i, j, rho in config],
        support=sorted(support),
        source_element=s,
        source_position=[float(v) for v in xa[s]],
        range_coords=[float(v) for v in rng_axis],
        cross_range_coords=[float(v) for v in cross_axis],
        pixel_order="row-major (range index, cross-range index)",
    )
    return assemble(A, x, beta=beta, noise_rng=rng_e, meta=meta)
