"""Sparco's problems 001-012, 902 and 903, each rebuilt from its definition (``probNNN.m``).

A definition is Sparco's: the operator ``A = M * B`` (measurement times sparsity
basis) as Spot builds it, the data ``b`` as Sparco forms it, and ``x0``, the
coefficients Sparco states, as ``x_true``. Indices are 0-based here (Sparco's
``cosCoef(5)`` is ``cos_coef[4]``).

Randomness: Sparco seeds MATLAB's generator (``rng(0)``) and draws everything from it;
here the same draws, in the same order and with the same distributions, come from
numpy's generator: the operator's from the family's matrix stream, the signal's from
its signal stream (so A stays fixed when only the signal's seed would change nothing,
and across noise levels). MATLAB's random stream is not reproduced: a random problem
is Sparco's construction, not Sparco's numbers. Problems 001, 002, 009 and 010 draw
nothing and are Sparco's exactly; 903's operator is deterministic, its signal random.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.sparse.linalg import LinearOperator

from ..partial_dct import PartialDCT
from .operators import (
    DCT,
    DFT,
    Adjoint,
    Convolution,
    Dictionary,
    Dirac,
    Heaviside,
    Matrix,
    Product,
    Restriction,
)
from .signals import blocks, matlab_linspace, matlab_round, unit_grid
from .wavelet import Wavelet

__all__ = ["Built", "Definition", "DEFINITIONS"]


@dataclass(frozen=True)
class Built:
    """One problem's data: ``A`` (operator or dense), Sparco's ``b`` and ``x0``, and what
    is known about A (``norm``, ``rank``: stated only where exact)."""

    A: np.ndarray | LinearOperator
    b: np.ndarray
    x0: np.ndarray
    facts: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Definition:
    """A Sparco problem: its number, Sparco's name for it, its size parameters with
    Sparco's defaults, the operator in Spot's words, and its builder."""

    number: int
    name: str
    title: str
    operator: str
    defaults: Mapping[str, Any]
    build: Callable[[dict[str, Any], np.random.Generator, np.random.Generator], Built]
    random: str  # what the seed draws: "nothing", "signal" or "operator and signal"


def _randperm(rng: np.random.Generator, n: int, k: int) -> np.ndarray:
    """Sparco's ``p = randperm(n); p = p(1:k)``."""
    return rng.permutation(n)[:k]


def _scaled(q: dict[str, Any], *names: str) -> list[int]:
    """Sparco's ``max(1, round(v * scale))`` for the size parameters of 007, 008, 011."""
    return [max(1, int(matlab_round(q[v] * q["scale"]))) for v in names]


def _p001(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n = q["n"]
    t = unit_grid(n)
    sine = 4.0 * np.sin(4 * np.pi * t)
    jump = -np.sign(t - 0.3) - np.sign(0.72 - t)
    F, H = DFT(n), Heaviside(n, normalized=True)
    x0 = np.concatenate([F.rmatvec(sine), H.solve(jump)])
    return Built(Dictionary([F, H]), sine + jump, x0)


def _p002(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n = q["n"]
    W = Wavelet(n, filter_length=2, levels=5)  # opHaar(n): Haar, 5 levels
    signal = blocks(n)
    # B is the Haar synthesis and x0 the Haar coefficients of the signal: Spot's wavelets
    # of Sparco's time applied the synthesis forward (today's Spot applies the analysis,
    # which would make x0 the synthesis of the signal; Sparco's published BP value,
    # 450.607153187972, is ||W s||_1 to 14 digits, ||W^T s||_1 is 1992.04)
    return Built(Adjoint(W), signal, W.matvec(signal), dict(norm=1.0, rank=n))


def _cosine_coefficients(q: dict[str, Any], rng_x: np.random.Generator,
                         fixed: dict[int, float]) -> np.ndarray:
    n, c = q["n"], q["c"]
    coef = np.zeros(n)
    if c is None:
        for i, v in fixed.items():
            coef[i] = v
    else:
        p = _randperm(rng_x, n, c)
        coef[p] = rng_x.standard_normal(c) * np.sqrt(n / 2)
    return coef


def _p003(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n, k = q["n"], q["k"]
    D = DCT(n)
    cos_coef = _cosine_coefficients(q, rng_x, {4: np.sqrt(n / 2) * 4, 12: np.sqrt(n / 2) * 2})
    cosine = D.rmatvec(cos_coef)
    spike = np.zeros(n)
    spike[_randperm(rng_x, n, k)] = rng_x.standard_normal(k)
    A = Dictionary([Adjoint(D), Dirac(n)])  # A A^T = 2 I
    return Built(A, cosine + spike, np.concatenate([cos_coef, spike]),
                 dict(norm=float(np.sqrt(2.0)), rank=n))


def _p004(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n, c, k = q["n"], q["c"], q["k"]
    F = DFT(n)
    t = np.arange(n) / n
    if c is None:
        sinusoid = 4.0 * np.sin(t * 4 * np.pi) + 3j * np.cos(t * 12 * np.pi)
        sin_coef = F.matvec(sinusoid)
    else:
        p = _randperm(rng_x, n, c)
        sin_coef = np.zeros(n, dtype=np.complex128)
        re = rng_x.standard_normal(c)
        sin_coef[p] = (re + 1j * rng_x.standard_normal(c)) * np.sqrt(n) / 2
        sinusoid = F.rmatvec(sin_coef)
    spike = np.zeros(n, dtype=np.complex128)
    p = _randperm(rng_x, n, k)
    re = rng_x.standard_normal(k)
    spike[p] = re + 1j * rng_x.standard_normal(k)
    A = Dictionary([Adjoint(F), Dirac(n)])  # A A^* = 2 I
    return Built(A, sinusoid + spike, np.concatenate([sin_coef, spike]),
                 dict(norm=float(np.sqrt(2.0)), rank=n))


def _p005(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n, m, k = q["n"], q["m"], q["k"]
    root = np.sqrt(n / 2)
    cos_coef = _cosine_coefficients(q, rng_x, {3: root * 2, 9: root * 3, 20: -root})
    spike = np.zeros(n)
    spike[_randperm(rng_x, n, k)] = rng_x.standard_normal(k)
    D = DCT(n)
    G = rng_a.standard_normal((m, n))  # opGaussian(m, n, 2): unit-norm columns
    G = G * (1.0 / np.sqrt(np.sum(G * G, axis=0)))
    signal = D.rmatvec(cos_coef) + spike
    A = Product(Matrix(G), Dictionary([Adjoint(D), Dirac(n)]))
    return Built(A, G @ signal, np.concatenate([cos_coef, spike]))


def _p006(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n, m, pieces = q["n"], q["m"], q["p"]
    edges = 1 + matlab_round(np.sort(np.concatenate([[0.0], rng_x.random(pieces - 1), [1.0]]))
                             * n).astype(np.int64)
    signal = np.zeros(n)
    for i in range(pieces):
        x = matlab_linspace(-3, 3, int(edges[i + 1] - edges[i]))
        c = matlab_round(rng_x.standard_normal(4) * 100) / 100
        signal[edges[i] - 1:edges[i + 1] - 1] = c[0] + c[1] * x + c[2] * x**2 + c[3] * x**3
    W = Wavelet(n, filter_length=8, levels=5)  # opWavelet(n, 1, 'Daubechies')
    G = rng_a.standard_normal((m, n))  # opGaussian(m, n, 1): i.i.d. N(0, 1), implicit
    # The sparsity basis is the synthesis W^T and x0 = W s, the wavelet coefficients, as
    # in 002. Sparco's file transposes the operator once more than its x0 (with either
    # convention of Spot's wavelets, A x0 = G W W s or G W^T W^T s, not b = G s); the
    # consistent reading is taken (docs/sparco.md).
    return Built(Product(Matrix(G), Adjoint(W)), G @ signal, W.matvec(signal))


def _orthonormal_rows(rng_a: np.random.Generator, m: int, n: int) -> np.ndarray:
    """opGaussian(m, n, 4): ``[Q, R] = qr(randn(n, m), 0); A = Q'``."""
    Q, _ = np.linalg.qr(rng_a.standard_normal((n, m)), mode="reduced")
    return np.ascontiguousarray(Q.T)


def _p007(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    k, m, n = _scaled(q, "k", "m", "n")
    spike = np.zeros(n)
    spike[_randperm(rng_x, n, k)] = np.sign(rng_x.standard_normal(k))
    G = _orthonormal_rows(rng_a, m, n)
    return Built(G, G @ spike, spike)


def _p008(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    k, m, n = _scaled(q, "k", "m", "n")
    p = _randperm(rng_x, n, k)
    signal = np.zeros(n, dtype=np.complex128)
    re = np.sign(rng_x.standard_normal(k))
    signal[p] = re + 1j * np.sign(rng_x.standard_normal(k))
    # a real matrix on complex data: held complex, so that the problem is
    G = _orthonormal_rows(rng_a, m, n).astype(np.complex128)
    return Built(G, G @ signal, signal)


def _p009(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n = q["n"]
    signal = blocks(n)
    x0 = np.concatenate([signal[:1], signal[1:] - signal[:-1]])
    return Built(Heaviside(n, normalized=False), signal, x0, dict(rank=n))


def _p010(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n = q["n"]
    signal = blocks(n)
    x0 = np.concatenate([signal[:1], signal[1:] - signal[:-1]]) * np.sqrt(np.arange(n, 0, -1.0))
    return Built(Heaviside(n, normalized=True), signal, x0, dict(rank=n))


def _p011(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    k, m, n = _scaled(q, "k", "m", "n")
    signal = np.zeros(n)
    signal[_randperm(rng_x, n, k)] = rng_x.standard_normal(k)
    G = rng_a.standard_normal((m, n))  # opGaussian(m, n): i.i.d. N(0, 1)
    return Built(G, G @ signal, signal)


def _p012(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    k, m, n, scale = q["k"], q["m"], q["n"], q["scale"]
    x0 = np.zeros(n)
    p = _randperm(rng_x, n, k)
    x0[p] = np.sign(rng_x.standard_normal(k)) * np.exp(matlab_linspace(np.log(scale), 0.0, k))
    rows = _randperm(rng_a, n, m)  # D(r, :), in randperm's order
    A = PartialDCT(n, rows)
    return Built(A, A.matvec(x0), x0, dict(norm=1.0, rank=m, rows=A.rows))


def _p902(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    k, n, gamma, xi = q["k"], q["n"], q["gamma"], q["xi"]
    xi = gamma if xi is None else xi
    x0 = np.zeros(n)
    p = _randperm(rng_x, n, k)
    sign = np.sign(rng_x.standard_normal(k))
    x0[p] = sign * rng_x.standard_normal(k)
    D = DCT(n)
    signal = D.matvec(x0)
    idx0 = np.arange(0, n, gamma)  # 0:gamma:n-1
    u = rng_a.random(idx0.size)
    perturb = matlab_round(xi / 2 * u * np.sign(rng_a.standard_normal(idx0.size)))
    idx = np.mod(idx0 + perturb.astype(np.int64), n)
    R = Restriction(n, idx)
    # a repeated sample repeats a row: ||R D|| = sqrt(its multiplicity), rank = distinct rows
    _, counts = np.unique(idx, return_counts=True)
    facts = dict(norm=float(np.sqrt(counts.max())), rank=int(counts.size), samples=R.idx)
    return Built(Product(R, D), signal[idx], x0, facts)


def _p903(q: dict[str, Any], rng_a: np.random.Generator, rng_x: np.random.Generator) -> Built:
    n, k = q["n"], q["k"]
    x0 = np.zeros(n)
    p = _randperm(rng_x, n, k)
    sign = np.sign(rng_x.random(k) - 0.5)
    x0[p] = sign * (0.1 + np.abs(rng_x.standard_normal(k)))
    sigma = 0.05
    u = matlab_linspace(-1, 1, n)
    kernel0 = np.exp(-0.5 * (u / sigma) ** 2)
    kernel1 = (u / -(sigma**2)) * kernel0
    kernel2 = (u / -(sigma**2)) * kernel1 + (-1 / sigma**2) * kernel0
    kernel2[:467] = 0  # Sparco's offsets, written for its default n = 1024
    kernel2 = kernel2 / kernel2[467]
    C = Convolution(n, kernel2[467:])
    # unit lower triangular, so invertible; but its singular values fall to 1e-16 ||C||
    # (the kernel is smooth): numerically rank-deficient, so no rank is stated
    return Built(C, C.matvec(x0), x0)


DEFINITIONS: dict[int, Definition] = {
    d.number: d
    for d in (
        Definition(1, "zheavisgn", "Heavisine signal", "[F, H]: unitary DFT, normalized "
                   "Heaviside", dict(n=1024), _p001, "nothing"),
        Definition(2, "blocksig", "Block signal", "W^T: Haar wavelet synthesis, 5 levels",
                   dict(n=1024), _p002, "nothing"),
        Definition(3, "cosspike", "Cosine with random spikes", "[D^T, I]: DCT, Dirac",
                   dict(c=None, k=120, n=1024), _p003, "signal"),
        Definition(4, "zsinspike", "Complex sinusoid with spikes",
                   "[F^*, I]: unitary DFT, Dirac", dict(c=None, k=120, n=1024), _p004,
                   "signal"),
        Definition(5, "gcosspike", "Cosine with spikes measured with Gaussian ensemble",
                   "G [D^T, I]: Gaussian (unit columns) times DCT, Dirac",
                   dict(c=None, k=60, m=300, n=1024), _p005, "operator and signal"),
        Definition(6, "p3poly", "Piecewise cubic polynomial",
                   "G W^T: Gaussian times Daubechies-8 wavelet synthesis, 5 levels",
                   dict(m=600, n=2048, p=5), _p006, "operator and signal"),
        Definition(7, "sgnspike", "Sign spikes, real domain",
                   "G: Gaussian, orthonormal rows", dict(k=20, m=600, n=2560, scale=1.0),
                   _p007, "operator and signal"),
        Definition(8, "zsgnspike", "Sign spikes, complex domain",
                   "G: Gaussian, orthonormal rows", dict(k=20, m=600, n=2560, scale=1.0),
                   _p008, "operator and signal"),
        Definition(9, "blkheavi", "Block signal with Heaviside matrix", "H: Heaviside",
                   dict(n=128), _p009, "nothing"),
        Definition(10, "blknheavi", "Block signal with normalized Heaviside matrix",
                   "H: Heaviside, unit columns", dict(n=1024), _p010, "nothing"),
        Definition(11, "gausspike", "Gaussian spikes, real domain", "G: Gaussian",
                   dict(k=32, m=256, n=1024, scale=1.0), _p011, "operator and signal"),
        Definition(12, "dcthdr", "Compressible signal, restricted DCT",
                   "R D: random rows of the DCT", dict(k=300, m=2000, n=8192, scale=1000.0),
                   _p012, "operator and signal"),
        Definition(902, "jitter", "Jittered sampling of cosine wave",
                   "R D: jittered samples of the DCT", dict(k=3, n=1000, gamma=5, xi=None),
                   _p902, "operator and signal"),
        Definition(903, "spiketrn", "Sparse spike deconvolution",
                   "C: truncated convolution", dict(k=12, n=1024), _p903, "signal"),
    )
}
