"""Sparco's problems 001-012, 902 and 903 rebuilt from their definitions (problem=N).

Sparco (van den Berg, Friedlander, Hennenfent, Herrmann, Saab, Yilmaz, "Sparco: a testing
framework for sparse reconstruction", 2007/2009) is the field's standard suite for BP
and BPDN solvers. Problems 001-012, 902 and 903 -- those that need no image, audio or
curvelet data -- are built here at Sparco's default sizes, with its size parameters
where it has them (``n``, ``m``, ``k``, ``c``, ``p``, ``scale``, ``gamma``, ``xi``:
``None`` is Sparco's default for the problem; a parameter the problem does not have is
refused). Operators stay operators (:mod:`.operators`, :mod:`.wavelet`); the dense
Gaussian matrices of 007, 008 and 011 are matrices. Definitions, randomness and what
differs from Sparco: :mod:`.problems` and docs/sparco.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...errors import InvalidParameter
from ...problem import Problem
from .._common import assemble, is_real, streams
from .problems import DEFINITIONS, Built, Definition

__all__ = ["NAME", "make", "DEFINITIONS", "Definition", "Built", "problem_parameters"]

NAME = "sparco"

#: Parameters that are counts (positive integers); the others are positive numbers,
#: ``c`` and ``xi`` may also be None (Sparco's deterministic coefficients; xi = gamma).
_COUNTS = ("n", "m", "k", "c", "p", "gamma")


def problem_parameters(problem: int) -> dict[str, Any]:
    """Sparco's size parameters of one problem and their defaults."""
    return dict(_definition(problem).defaults)


def _definition(problem: Any) -> Definition:
    if isinstance(problem, bool) or not isinstance(problem, (int, np.integer)) \
            or int(problem) not in DEFINITIONS:
        raise InvalidParameter(
            f"sparco has no problem {problem!r}; available: "
            f"{', '.join(f'{d:03d}' for d in DEFINITIONS)} (as integers: problem=2)"
        )
    return DEFINITIONS[int(problem)]


def _resolve(d: Definition, given: dict[str, Any]) -> dict[str, Any]:
    extra = sorted(k for k, v in given.items() if v is not None and k not in d.defaults)
    if extra:
        raise InvalidParameter(
            f"sparco problem {d.number:03d} has no parameter {', '.join(map(repr, extra))}; "
            f"its parameters: {', '.join(d.defaults)}"
        )
    q = dict(d.defaults)
    q.update({k: v for k, v in given.items() if v is not None and k in d.defaults})
    for key, v in q.items():
        if v is None:
            continue
        if key in _COUNTS:
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
                raise InvalidParameter(f"sparco problem {d.number:03d}: {key} must be a "
                                       f"positive integer, got {v!r}")
            q[key] = int(v)
        elif not is_real(v) or v <= 0:
            raise InvalidParameter(f"sparco problem {d.number:03d}: {key} must be a positive "
                                   f"number, got {v!r}")
        else:
            q[key] = float(v)
    _check_sizes(d, q)
    return q


def _check_sizes(d: Definition, q: dict[str, Any]) -> None:
    """Refuse the sizes Sparco's own definition cannot take, in one line."""
    where = f"sparco problem {d.number:03d}"
    n = q["n"]
    scale = q.get("scale", 1.0) if d.number in (7, 8, 11) else 1.0
    sized = {v: max(1, int(np.floor(q[v] * scale + 0.5))) for v in ("k", "m", "n") if v in q}
    n = sized.get("n", n)
    if d.number in (2, 6) and n % 32:
        raise InvalidParameter(f"{where}: n must be a multiple of 2^5 = 32 (5 wavelet levels), "
                               f"got {n}")
    if d.number == 903 and n <= 467:
        raise InvalidParameter(f"{where}: n must exceed 467 (Sparco's kernel starts at "
                               f"sample 468), got {n}")
    if "m" in sized and sized["m"] >= n:
        raise InvalidParameter(f"{where}: need m < n, got m={sized['m']}, n={n}")
    if "k" in sized and sized["k"] > n:
        raise InvalidParameter(f"{where}: need k <= n, got k={sized['k']}, n={n}")
    if q.get("c") is not None and q["c"] > n:
        raise InvalidParameter(f"{where}: need c <= n, got c={q['c']}, n={n}")
    if d.number == 6 and q["p"] > n:
        raise InvalidParameter(f"{where}: need p <= n pieces, got p={q['p']}, n={n}")
    if d.number == 902 and q["gamma"] >= n:
        raise InvalidParameter(f"{where}: need gamma < n, got gamma={q['gamma']}, n={n}")


def make(
    *,
    seed: int = 0,
    beta: float = 0.0,
    problem: int | None = None,
    n: int | None = None,
    m: int | None = None,
    k: int | None = None,
    c: int | None = None,
    p: int | None = None,
    scale: float | None = None,
    gamma: int | None = None,
    xi: float | None = None,
) -> Problem:
    """Sparco's problem ``problem`` (1-12, 902, 903), rebuilt from its definition.

    Parameters
    ----------
    problem : int
        Sparco's number: 1 for ``prob001``, 902 for ``prob902``.
    n, m, k, c, p, scale, gamma, xi
        Sparco's size parameters of that problem (None: its default). ``scale`` is a size
        factor in 007, 008 and 011 and the dynamic range in 012, as in Sparco.

    ``x_true`` is Sparco's ``x0``; ``meta["sparco"]`` holds Sparco's name and title of
    the problem and the operator in Spot's words.
    """
    if problem is None:
        raise InvalidParameter(
            f"sparco needs problem= (one of {', '.join(str(d) for d in DEFINITIONS)})"
        )
    d = _definition(problem)
    q = _resolve(d, dict(n=n, m=m, k=k, c=c, p=p, scale=scale, gamma=gamma, xi=xi))
    rng_a, rng_x, rng_e = streams(seed)
    built = d.build(q, rng_a, rng_x)
    facts = dict(built.facts)
    meta = dict(family=NAME, params=dict(problem=d.number, **q), seed=int(seed),
                sparco=dict(number=d.number, name=d.name, title=d.title,
                            operator=d.operator, random=d.random), **facts)
    return assemble(built.A, built.x0, beta=beta, noise_rng=rng_e, meta=meta, b=built.b)
