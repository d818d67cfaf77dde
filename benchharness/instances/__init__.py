"""Instance families: ``make(name, *, seed, beta=0.0, **params) -> Problem``.

Each family is a module with one builder function and its parameters' defaults;
the registry below lists them in the order ``available()`` and ``list`` show.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from ..errors import InvalidParameter, UnknownFamily
from ..problem import Problem
from . import (
    array_imaging,
    bernoulli,
    certified,
    certified_lasso,
    from_file,
    gaussian,
    partial_dct,
    sparco,
)
from ._common import check_dense_fits

__all__ = ["Family", "make", "available", "get", "FAMILIES", "check_fits"]


@dataclass(frozen=True)
class Family:
    """A registered family: its builder and the parameters it accepts with their defaults."""

    name: str
    build: Callable[..., Problem]
    summary: str

    @property
    def params(self) -> dict[str, Any]:
        """Parameter name -> default, in the builder's order (seed and beta excluded)."""
        sig = inspect.signature(self.build)
        return {
            k: p.default
            for k, p in sig.parameters.items()
            if k not in ("seed", "beta") and p.kind is p.KEYWORD_ONLY
        }


def _family(module: Any) -> Family:
    return Family(module.NAME, module.make, (module.__doc__ or "").strip().splitlines()[0])


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        _family(gaussian),
        _family(bernoulli),
        _family(partial_dct),
        _family(array_imaging),
        _family(certified),
        _family(certified_lasso),
        _family(sparco),
        _family(from_file),
    )
}


def available() -> list[str]:
    """Names of the registered families, in registry order."""
    return list(FAMILIES)


def get(name: str) -> Family:
    try:
        return FAMILIES[name]
    except KeyError:
        raise UnknownFamily(
            f"unknown instance family {name!r}; available: {', '.join(FAMILIES)}"
        ) from None


def make(name: str, *, seed: int = 0, beta: float = 0.0, **params: Any) -> Problem:
    """Build one instance of family ``name``, deterministic in ``seed``."""
    fam = get(name)
    unknown = sorted(set(params) - set(fam.params))
    if unknown:
        raise InvalidParameter(
            f"family {name!r} has no parameter {', '.join(map(repr, unknown))}; "
            f"its parameters: {', '.join(fam.params) or '(none)'}"
        )
    check_fits(name, params)
    return fam.build(seed=seed, beta=beta, **params)


def check_fits(name: str, params: dict[str, Any]) -> None:
    """Refuse (:class:`InvalidParameter`, one line) a dense instance of family ``name``
    whose matrix would not fit in memory, naming its size and the matrix-free families;
    the parameters not given take the family's defaults."""
    fam = get(name)
    check_dense_fits(name, {**fam.params, **params})
