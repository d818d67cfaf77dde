"""The validated case and its grid: instance configurations, algorithm grids, cells.

A :class:`Case` holds what its file says, checked; :meth:`Case.cells` expands the grid
instance x beta x seed x algorithm x alpha (x sigma on noisy cells) into :class:`Cell`
objects with ids that depend on their inputs only.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from itertools import product
from pathlib import Path
from typing import Any

import numpy as np

from ..metrics import CellIdentity
from ..truth.settings import DEFAULT_TIME_LIMIT
from ..vocabulary import Objective

__all__ = ["InstanceSpec", "InstanceGroup", "AlgorithmGrid", "TruthTable", "Cell", "Case",
           "ProblemKey", "problem_key", "settings_label", "DEFAULT_POINT", "is_path_param",
           "canonical"]


def is_path_param(name: str) -> bool:
    """Whether a family parameter holds a data file (``path``, ``*_path``).

    Relative paths are taken from the case file's folder, and the file must exist.
    """
    return name == "path" or name.endswith("_path")



def canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _format_value(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v, separators=(",", ":"))


@dataclass(frozen=True)
class InstanceSpec:
    """One instance configuration: a family and its parameters (seed and beta come later).

    ``params`` are the parameters the case sets (they make the :attr:`name`); ``resolved``
    adds the family's defaults (they make the cell id and the ``params`` column).
    """

    family: str
    params: Mapping[str, Any]
    resolved: Mapping[str, Any]
    where: str = ""  # the case key it came from, e.g. "instances[1]"
    base_dir: str | None = None  # the case file's folder, for relative data paths

    @property
    def name(self) -> str:
        """``gaussian[k=10,m=100,n=400]``: the family and the set parameters, sorted."""
        if not self.params:
            return self.family
        inner = ",".join(f"{k}={_format_value(self.params[k])}" for k in sorted(self.params))
        return f"{self.family}[{inner}]"

    @property
    def params_json(self) -> str:
        return canonical(self.resolved)

    def call_params(self) -> dict[str, Any]:
        """The family's keyword arguments, with data paths taken from the case's folder."""
        out = dict(self.params)
        for key, value in out.items():
            if is_path_param(key) and self.base_dir is not None:
                out[key] = str(Path(self.base_dir) / os.path.expanduser(value))
        return out

    def make(self, *, seed: int, beta: float) -> Any:
        """The Problem of this configuration at ``seed`` and noise level ``beta``."""
        from .. import instances

        return instances.make(self.family, seed=seed, beta=beta, **self.call_params())


#: What identifies a problem: family, resolved parameters (JSON), seed, beta.
ProblemKey = tuple[str, str, int, float]


def problem_key(spec: InstanceSpec, seed: int, beta: float) -> ProblemKey:
    """The key of the problem ``spec`` gives at (seed, beta): cells with it share truths."""
    return (spec.family, spec.params_json, seed, beta)


@dataclass(frozen=True)
class InstanceGroup:
    """One ``[[instances]]`` table: its configurations (the sweep), their seeds and betas,
    and the keys of the algorithm tables it is crossed with (None: all of them)."""

    specs: tuple[InstanceSpec, ...]
    seeds: tuple[int, ...]
    betas: tuple[float, ...]
    algorithms: tuple[str, ...] | None = None
    #: BPDN bounds in units of the noise's expected norm (``beta ||A x_true||``, or
    #: ``noise_norm`` when given); () for none
    sigmas: tuple[float, ...] = ()
    #: the absolute expected norm of the noise already in a file's y (``from_file``)
    noise_norm: float | None = None

    def sigmas_at(self, beta: float) -> tuple[float | None, ...]:
        """The sigma sweep of the cells at ``beta``: (None,) on noise-free data."""
        noisy = beta > 0 or self.noise_norm is not None
        return self.sigmas if noisy and self.sigmas else (None,)


@dataclass(frozen=True)
class AlgorithmGrid:
    """One ``[algorithms.KEY]`` table: the alpha grid, the stopping rule and the settings.

    ``function`` is what ``algorithms.get`` resolves (a registered name or
    ``"module:function"``); ``name`` is the ``algorithm`` column: the registered name,
    or the table's key when the table names its ``function`` (a variant).
    """

    name: str
    function: str
    solves: Objective
    key: str  # the table's key in the case file
    alphas: tuple[float, ...]
    max_iter: int
    tol: float
    settings: Mapping[str, Any] = field(default_factory=dict)
    swept: tuple[str, ...] = ()  # the settings the table sweeps over (a list in the file)

    @property
    def settings_label(self) -> str:
        """The settings as ``name=value`` sorted by name, ``", "``-joined; "" for none (the
        method's defaults). The ``settings`` column of results and a batch's key."""
        return settings_label(self.settings)


#: A sweep's value for "the method's own default" (the setting is left out).
DEFAULT_POINT = "default"


def settings_label(settings: Mapping[str, Any]) -> str:
    """``{"dt": 0.9, "step_rule": "fixed"} -> "dt=0.9, step_rule=fixed"``."""
    return ", ".join(f"{k}={_format_value(v)}" for k, v in sorted(settings.items()))


@dataclass(frozen=True)
class TruthTable:
    """A case's ``[truth]`` table: the solver's time limit and the on-disk cache (the
    solver settings themselves are ``truth.TruthSettings``)."""

    time_limit: float = DEFAULT_TIME_LIMIT  # seconds per solver call
    cache: str | None = None  # resolved against the case's folder; None: the runner's default


@dataclass(frozen=True)
class Cell:
    """One point of the grid: an instance at (seed, beta), one algorithm at one alpha."""

    instance: InstanceSpec
    seed: int
    beta: float
    algorithm: AlgorithmGrid
    alpha: float
    sigma: float | None = None  # BPDN bound in noise units; None on noise-free cells

    @cached_property
    def cell_id(self) -> str:
        """A hash of everything that determines the cell's result (not its case or place).

        SHA-256 of the canonical JSON of family, resolved family parameters, seed, beta,
        the algorithm's function, alpha, its settings, max_iter and tol, and sigma when
        the cell has one (so that cells without sigma keep their ids); 16 hex digits.
        """
        a = self.algorithm
        identity = {
            "family": self.instance.family,
            "params": self.instance.resolved,
            "seed": self.seed,
            "beta": self.beta,
            "algorithm": a.function,
            "alpha": self.alpha,
            "settings": dict(a.settings),
            "max_iter": a.max_iter,
            "tol": a.tol,
        }
        if self.sigma is not None:
            identity["sigma"] = self.sigma
        return hashlib.sha256(canonical(identity).encode()).hexdigest()[:16]

    @property
    def seed_sequence(self) -> np.random.SeedSequence:
        """The cell's own random stream, derived from its id (not from its place in the grid)."""
        return np.random.SeedSequence(int(self.cell_id, 16))

    @property
    def problem_key(self) -> ProblemKey:
        return problem_key(self.instance, self.seed, self.beta)

    @property
    def identity(self) -> CellIdentity:
        """What the cell's result row records of it (:mod:`benchharness.metrics`)."""
        a = self.algorithm
        return CellIdentity(
            cell_id=self.cell_id, family=self.instance.family, instance=self.instance.name,
            params=self.instance.params_json, seed=self.seed, beta=self.beta,
            algorithm=a.name, settings=a.settings_label, alpha=self.alpha, solves=a.solves,
            max_iter=a.max_iter, sigma=self.sigma)

    @property
    def label(self) -> str:
        a = self.algorithm
        settings = f"[{a.settings_label or 'defaults'}]" if a.swept else ""
        sigma = "" if self.sigma is None else f" sigma={self.sigma:g}"
        return (f"{self.algorithm.name}{settings} alpha={self.alpha:g} {self.instance.name} "
                f"beta={self.beta:g}{sigma} seed={self.seed}")


@dataclass(frozen=True)
class Case:
    """A validated case file."""

    name: str
    source: str  # the file it was read from (for messages)
    text: str  # the TOML text, stored in the run's manifest
    base_dir: str  # the case file's folder
    description: str
    groups: tuple[InstanceGroup, ...]
    algorithms: tuple[AlgorithmGrid, ...]
    support_threshold: float
    solved_threshold: float
    truth: TruthTable
    compare: Mapping[str, int | float | bool]

    def cells(self) -> list[Cell]:
        """The grid, in the order of the file: instance x beta x seed x algorithm x alpha
        x sigma (sigma only on noisy cells)."""
        return list(self._iter_cells())

    def _iter_cells(self) -> Iterator[Cell]:
        for group in self.groups:
            grids = [g for g in self.algorithms
                     if group.algorithms is None or g.key in group.algorithms]
            for spec, beta, seed in product(group.specs, group.betas, group.seeds):
                for grid in grids:
                    for alpha in grid.alphas:
                        for sigma in group.sigmas_at(beta):
                            yield Cell(spec, seed, beta, grid, alpha, sigma)

    @property
    def instance_specs(self) -> list[InstanceSpec]:
        return [s for g in self.groups for s in g.specs]


