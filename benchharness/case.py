"""Case files: the TOML schema of a sweep, its validation, and its expansion into cells.

A case names instance families and their parameters, noise levels ``beta``, seeds,
algorithms with their ``alpha`` grids, and the run settings (``docs/cases.md`` has the
format with a commented example). :func:`load_case` reads and validates a file;
every problem is an :class:`InvalidCase` whose message names the file, the key and
what is wrong. :meth:`Case.cells` expands the grid

    instance x beta x seed x algorithm x alpha

into :class:`Cell` objects, each with a stable id (:attr:`Cell.cell_id`, a hash of its
inputs, independent of the case and of the order of the grid) and a
``numpy.random.SeedSequence`` derived from that id.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import tomllib
import warnings
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, partial
from itertools import product
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError

from .algorithms import DEFAULT_MAX_ITER, DEFAULT_TOL
from .errors import BenchharnessError, CaseWarning, InvalidCase
from .metrics import SOLVED_THRESHOLD, SUPPORT_THRESHOLD, CellIdentity
from .truth.settings import DEFAULT_TIME_LIMIT
from .vocabulary import Objective

__all__ = [
    "Case",
    "Cell",
    "InstanceSpec",
    "InstanceGroup",
    "AlgorithmGrid",
    "TruthOptions",
    "load_case",
    "parse_case",
    "find_case",
    "CASES_DIR",
    "is_path_param",
    "problem_key",
    "ProblemKey",
]

#: Where ``run NAME`` looks for ``NAME.toml`` (relative to the current folder, then to
#: the project's source checkout).
CASES_DIR = "cases"


def is_path_param(name: str) -> bool:
    """Whether a family parameter holds a data file (``path``, ``*_path``).

    Relative paths are taken from the case file's folder, and the file must exist.
    """
    return name == "path" or name.endswith("_path")


# -- value checks (pydantic validators: a ValueError's text is the message) ---------------------
def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number_grid(value: Any, *, what: str, positive: bool) -> tuple[float, ...] | None:
    """A number or a non-empty list of numbers -> a tuple of distinct floats, in order."""
    if value is None:  # not given: the case-level grid applies
        return None
    values = value if isinstance(value, list) else [value]
    if not values:
        raise ValueError(f"empty grid: give at least one {what}")
    out: list[float] = []
    for v in values:
        if not _is_number(v) or not math.isfinite(v):
            raise ValueError(f"each {what} must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise ValueError(f"each {what} must be > 0, got {v!r}")
        if not positive and v < 0:
            raise ValueError(f"each {what} must be >= 0, got {v!r}")
        if float(v) in out:
            raise ValueError(f"{what} {v!r} is listed twice")
        out.append(float(v))
    return tuple(out)


def _seed_list(value: Any) -> tuple[int, ...] | None:
    """``seeds = 3`` means seeds 0, 1, 2; ``seeds = [4, 7]`` those seeds."""
    if value is None:  # not given: the case-level seeds apply
        return None
    if isinstance(value, int) and not isinstance(value, bool):
        if value < 1:
            raise ValueError(f"a seed count must be >= 1, got {value}")
        return tuple(range(value))
    if not isinstance(value, list):
        raise ValueError(f"must be a count or a list of seeds, got {value!r}")
    if not value:
        raise ValueError("empty grid: give a seed count or at least one seed")
    for s in value:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise ValueError(f"each seed must be an integer >= 0, got {s!r}")
    if len(set(value)) != len(value):
        raise ValueError(f"seeds are listed twice: {value}")
    return tuple(value)


def _threshold_value(value: Any) -> Any:
    """A ``[compare]`` threshold as written (the compare package judges its range)."""
    if not isinstance(value, (int, float, bool)):
        raise ValueError(f"must be a number or true/false, got {value!r}")
    return value


Seeds = Annotated[tuple[int, ...] | None, BeforeValidator(_seed_list)]
Betas = Annotated[tuple[float, ...] | None,
                  BeforeValidator(partial(_number_grid, what="beta (noise level)",
                                          positive=False))]
Alphas = Annotated[tuple[float, ...], BeforeValidator(partial(_number_grid, what="alpha",
                                                              positive=True))]
Sigmas = Annotated[tuple[float, ...] | None,
                   BeforeValidator(partial(_number_grid, what="sigma (BPDN bound, in units of "
                                           "the noise's expected norm)", positive=True))]
Threshold = Annotated[bool | int | float, BeforeValidator(_threshold_value)]


# -- the raw schema (pydantic) ---------------------------------------------------------------
_STRICT = ConfigDict(strict=True, extra="forbid")
_OPEN = ConfigDict(strict=True, extra="allow")


class _TruthModel(BaseModel):
    model_config = _STRICT
    time_limit: float = Field(default=DEFAULT_TIME_LIMIT, gt=0, allow_inf_nan=False)
    cache: str | None = None


class _InstanceModel(BaseModel):
    model_config = _OPEN  # the extra keys are family parameters, checked against the family
    family: str
    seeds: Seeds = None
    beta: Betas = None
    sigma: Sigmas = None
    noise_norm: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    sweep: dict[str, list[Any]] = Field(default_factory=dict)
    algorithms: list[str] | None = Field(default=None, min_length=1)


class _AlgorithmModel(BaseModel):
    model_config = _OPEN  # the extra keys are settings of the algorithm's function
    alpha: Alphas
    function: str | None = None
    max_iter: int | None = Field(default=None, gt=0)
    tol: float | None = Field(default=None, ge=0, allow_inf_nan=False)


class _CaseModel(BaseModel):
    model_config = _STRICT
    description: str = ""
    seeds: Seeds = (0,)
    beta: Betas = (0.0,)
    sigma: Sigmas = None
    max_iter: int = Field(default=DEFAULT_MAX_ITER, gt=0)
    tol: float = Field(default=DEFAULT_TOL, ge=0, allow_inf_nan=False)
    support_threshold: float = Field(default=SUPPORT_THRESHOLD, gt=0, lt=1)
    solved_threshold: float = Field(default=SOLVED_THRESHOLD, gt=0, allow_inf_nan=False)
    truth: _TruthModel = Field(default_factory=_TruthModel)
    instances: list[_InstanceModel] = Field(min_length=1)
    algorithms: dict[str, _AlgorithmModel] = Field(min_length=1)
    compare: dict[str, Threshold] = Field(default_factory=dict)


_TYPE_WORDS = {
    "int_type": "must be an integer",
    "int_from_float": "must be an integer",
    "float_type": "must be a number",
    "string_type": "must be a string",
    "bool_type": "must be true or false",
    "list_type": "must be a list",
    "dict_type": "must be a table",
    "model_type": "must be a table",
    "greater_than": "must be > {gt}",
    "greater_than_equal": "must be >= {ge}",
    "less_than": "must be < {lt}",
    "finite_number": "must be a finite number",
    "too_short": "must not be empty",
    "missing": "is required",
    "extra_forbidden": "unknown key",
}

#: The keys of each closed table, for the message about an unknown key.
_KNOWN_KEYS: dict[tuple[str, ...], type[BaseModel]] = {(): _CaseModel, ("truth",): _TruthModel}


def _loc(parts: Sequence[Any]) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            key = str(p)
            if not key.replace("_", "").isalnum():
                key = json.dumps(key)
            out += f".{key}" if out else key
    return out or "(top level)"


def _explain(error: Mapping[str, Any]) -> str:
    kind = str(error["type"])
    ctx = error.get("ctx") or {}
    if kind == "value_error":
        return str(ctx.get("error", error["msg"]))
    words = _TYPE_WORDS.get(kind)
    if words is None:
        words = str(error["msg"]).lower()
    else:
        words = words.format(**ctx)
    if kind == "extra_forbidden":
        model = _KNOWN_KEYS.get(tuple(error["loc"][:-1]))
        if model is not None:
            words += f" (known keys: {', '.join(model.model_fields)})"
    elif kind not in ("missing", "too_short"):
        words += f", got {error.get('input')!r}"
    return words


def _validation_message(exc: ValidationError) -> str:
    errors = exc.errors()
    # A union tries each member; report the first error per key only.
    seen: dict[str, str] = {}
    for err in errors:
        seen.setdefault(_loc(err["loc"]), _explain(err))
    loc, what = next(iter(seen.items()))
    more = f" (and {len(seen) - 1} more problem(s))" if len(seen) > 1 else ""
    return f"{loc}: {what}{more}"


class _Bad(Exception):
    """A value problem at a location; turned into InvalidCase with the file's name."""

    def __init__(self, loc: str, what: str):
        super().__init__(f"{loc}: {what}")


def _like_default(loc: str, value: Any, default: Any) -> Any:
    """``value`` checked against the type of a parameter's default (None: anything)."""
    if isinstance(default, bool):
        ok, want = isinstance(value, bool), "true or false"
    elif isinstance(default, int):
        ok, want = isinstance(value, int) and not isinstance(value, bool), "an integer"
    elif isinstance(default, float):
        ok, want = _is_number(value), "a number"
        if ok:
            value = float(value)
    elif isinstance(default, str):
        ok, want = isinstance(value, str), "a string"
    elif isinstance(default, (list, tuple)):
        ok, want = isinstance(value, list), "a list"
    else:
        return value
    if not ok:
        raise _Bad(loc, f"must be {want}, got {value!r}")
    return value


def _plain(value: Any) -> Any:
    """Defaults as TOML would give them: tuples become lists."""
    return json.loads(json.dumps(value))


def _canonical(obj: Any) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _format_value(v: Any) -> str:
    return v if isinstance(v, str) else json.dumps(v, separators=(",", ":"))


# -- the validated case ----------------------------------------------------------------------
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
        return _canonical(self.resolved)

    def call_params(self) -> dict[str, Any]:
        """The family's keyword arguments, with data paths taken from the case's folder."""
        out = dict(self.params)
        for key, value in out.items():
            if is_path_param(key) and self.base_dir is not None:
                out[key] = str(Path(self.base_dir) / os.path.expanduser(value))
        return out

    def make(self, *, seed: int, beta: float) -> Any:
        """The Problem of this configuration at ``seed`` and noise level ``beta``."""
        from . import instances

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
class TruthOptions:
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
        return hashlib.sha256(_canonical(identity).encode()).hexdigest()[:16]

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
    truth: TruthOptions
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


# -- building the case from the raw schema ---------------------------------------------------
def _expand_sweep(loc: str, family: Any, fixed: Mapping[str, Any],
                  sweep: Mapping[str, list[Any]]) -> list[dict[str, Any]]:
    """The product over the sweep's keys; a key ``"m, n"`` couples parameters as tuples."""
    axes: list[list[dict[str, Any]]] = []
    taken = set(fixed)
    for key, values in sweep.items():
        where = f"{loc}.sweep.{_loc([key])}"
        names = [s.strip() for s in key.split(",")]
        if not all(names):
            raise _Bad(where, "a coupled key lists names separated by commas, e.g. \"m, n\"")
        for name in names:
            if name not in family.params:
                raise _Bad(where, f"family {family.name!r} has no parameter {name!r}; "
                                  f"its parameters: {', '.join(family.params)}")
            if name in taken:
                raise _Bad(where, f"parameter {name!r} is set twice (fixed or in another key)")
            taken.add(name)
        if not values:
            raise _Bad(where, "empty grid: give at least one value")
        axis = []
        for i, v in enumerate(values):
            if len(names) > 1:
                if not isinstance(v, list) or len(v) != len(names):
                    raise _Bad(f"{where}[{i}]", f"must be a list of {len(names)} values "
                                                f"({', '.join(names)}), got {v!r}")
                point = dict(zip(names, v, strict=True))
            else:
                point = {names[0]: v}
            axis.append({k: _like_default(f"{where}[{i}]", val, family.params[k])
                         for k, val in point.items()})
        axes.append(axis)
    return [dict(fixed, **{k: v for p in combo for k, v in p.items()})
            for combo in product(*axes)]


def _check_paths(loc: str, params: Mapping[str, Any], base_dir: Path) -> None:
    for key, value in params.items():
        if is_path_param(key):
            if not isinstance(value, str) or not value:
                raise _Bad(f"{loc}.{key}", f"must be a file path, got {value!r}")
            path = base_dir / os.path.expanduser(value)
            if not path.is_file():
                raise _Bad(f"{loc}.{key}", f"no such data file: {path}")


def _group(i: int, raw: _InstanceModel, case: _CaseModel, base_dir: Path) -> InstanceGroup:
    from . import instances

    loc = f"instances[{i}]"
    try:
        family = instances.get(raw.family)
    except BenchharnessError as exc:
        raise _Bad(f"{loc}.family", str(exc)) from None
    fixed: dict[str, Any] = {}
    for key, value in (raw.model_extra or {}).items():
        if key not in family.params:
            raise _Bad(f"{loc}.{key}", f"family {family.name!r} has no parameter {key!r}; its "
                                       f"parameters: {', '.join(family.params) or '(none)'}")
        fixed[key] = _like_default(f"{loc}.{key}", value, family.params[key])
    points = _expand_sweep(loc, family, fixed, raw.sweep)
    defaults = _plain(family.params)
    specs = []
    for params in points:
        _check_paths(loc, params, base_dir)
        try:  # a dense matrix that cannot fit in memory: refused here, not mid-run
            instances.check_fits(family.name, {**defaults, **params})
        except BenchharnessError as exc:
            raise _Bad(loc, str(exc)) from None
        specs.append(InstanceSpec(
            family=family.name,
            params=dict(sorted(params.items())),
            resolved=dict(sorted({**defaults, **params}.items())),
            where=loc,
            base_dir=str(base_dir),
        ))
    seeds = raw.seeds if raw.seeds is not None else case.seeds
    betas = raw.beta if raw.beta is not None else case.beta
    sigmas = raw.sigma if raw.sigma is not None else (case.sigma or ())
    assert seeds is not None and betas is not None  # the case level has defaults
    if raw.sigma is not None and raw.noise_norm is None and not any(b > 0 for b in betas):
        raise _Bad(f"{loc}.sigma", "sigma is in units of the noise's expected norm, and "
                                   "this table has no noise: give beta > 0, or noise_norm "
                                   "(the norm of the noise already in the file's y)")
    chosen = None
    if raw.algorithms is not None:
        unknown = [k for k in raw.algorithms if k not in case.algorithms]
        if unknown:
            raise _Bad(f"{loc}.algorithms", f"no algorithm table {unknown[0]!r} in the case; "
                                            f"its tables: {', '.join(case.algorithms)}")
        chosen = tuple(raw.algorithms)
    return InstanceGroup(tuple(specs), seeds, betas, chosen, tuple(sigmas), raw.noise_norm)


def _algorithm(key: str, raw: _AlgorithmModel, case: _CaseModel) -> list[AlgorithmGrid]:
    """The grids of one ``[algorithms.KEY]`` table: one per point of its settings sweep.

    A list given for a setting whose default is not a list is a sweep (``dt = [0.5,
    0.9]``); several sweeps expand to their product, like alpha into cells. The value
    ``"default"`` in a sweep leaves the setting out (the method's own default), so a
    sweep can hold the default it is compared with: ``dt = ["default", 0.5, 0.9]``.
    """
    from . import algorithms

    loc = _loc(["algorithms", key])
    ref = raw.function if raw.function is not None else key
    try:
        spec = algorithms.get(ref)
    except (BenchharnessError, ImportError, AttributeError) as exc:
        raise _Bad(loc if raw.function is None else f"{loc}.function", str(exc)) from None
    settings = dict(raw.model_extra or {})
    try:
        spec.check_settings(settings)
    except BenchharnessError as exc:
        raise _Bad(f"{loc}.{sorted(set(settings) - set(spec.settings))[0]}", str(exc)) from None
    known = spec.settings
    axes: list[list[tuple[str, Any]]] = []
    swept: list[str] = []
    for name, value in sorted(settings.items()):
        default = known.get(name)
        if isinstance(value, list) and not isinstance(default, (list, tuple)):
            if not value:
                raise _Bad(f"{loc}.{name}", "empty sweep: give at least one value")
            points = [v if v == DEFAULT_POINT else _like_default(f"{loc}.{name}[{i}]", v, default)
                      for i, v in enumerate(value)]
            if len({_canonical(v) for v in points}) != len(points):
                raise _Bad(f"{loc}.{name}", f"repeats a value: {value!r}")
            axes.append([(name, v) for v in points])
            swept.append(name)
        else:
            axes.append([(name, _like_default(f"{loc}.{name}", value, default))])
    return [AlgorithmGrid(
        name=key if raw.function is not None else spec.name,
        function=ref,
        solves=Objective(spec.solves),
        key=key,
        alphas=raw.alpha,
        max_iter=raw.max_iter if raw.max_iter is not None else case.max_iter,
        tol=raw.tol if raw.tol is not None else case.tol,
        settings={k: v for k, v in point if v != DEFAULT_POINT},
        swept=tuple(swept),
    ) for point in product(*axes)]


def _check_unique(case: Case) -> None:
    names: dict[str, str] = {}
    for grid in case.algorithms:
        other = names.setdefault(grid.name, grid.function)
        if other != grid.function:
            raise _Bad(_loc(["algorithms", grid.function]),
                       f"algorithm {grid.name!r} is already in the case (as {other!r}); give a "
                       f"variant a key of its own and set function = {grid.function!r}")
    seen: dict[str, Cell] = {}
    for cell in case.cells():
        twin = seen.setdefault(cell.cell_id, cell)
        if twin is cell:
            continue
        if twin.algorithm.name != cell.algorithm.name:
            raise _Bad(_loc(["algorithms", cell.algorithm.name]),
                       f"repeats algorithms.{twin.algorithm.name} (the same function, "
                       f"settings and alpha {cell.alpha:g}): give it other settings")
        raise _Bad(cell.instance.where, f"repeats a cell of {twin.instance.where}: "
                                        f"{cell.label}")


def parse_case(text: str, *, name: str, source: str, base_dir: str | os.PathLike[str]) -> Case:
    """Validate the TOML ``text`` of a case; ``source`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidCase(f"{source}: malformed TOML: {exc}") from None
    try:
        raw = _CaseModel.model_validate(data)
    except ValidationError as exc:
        raise InvalidCase(f"{source}: {_validation_message(exc)}") from None
    base = Path(base_dir)
    try:
        groups = tuple(_group(i, g, raw, base) for i, g in enumerate(raw.instances))
        if raw.sigma and not any(g.sigmas_at(b) != (None,) for g in groups for b in g.betas):
            raise _Bad("sigma", "sigma is in units of the noise's expected norm, and no "
                                "instance table has noise: give beta > 0, or noise_norm")
        grids = tuple(g for k, a in raw.algorithms.items() for g in _algorithm(k, a, raw))
        cache = raw.truth.cache
        case = Case(
            name=name,
            source=source,
            text=text,
            base_dir=str(base),
            description=raw.description,
            groups=groups,
            algorithms=grids,
            support_threshold=raw.support_threshold,
            solved_threshold=raw.solved_threshold,
            truth=TruthOptions(
                time_limit=raw.truth.time_limit,
                cache=None if cache is None else str(base / os.path.expanduser(cache)),
            ),
            compare=dict(raw.compare),
        )
        _check_unique(case)
    except _Bad as exc:
        raise InvalidCase(f"{source}: {exc}") from None
    _warn_trivial(case)
    return case


def _warn_trivial(case: Case) -> None:
    """LASSO at alpha >= 1 (tau >= ||A^* y||_inf) has the solution x = 0: a method stops
    after one iteration and counts as solved. Allowed (a check of that fact), but said."""
    for grid in {g.key: g for g in case.algorithms}.values():  # once per table
        trivial = [a for a in grid.alphas if a >= 1]
        if grid.solves == Objective.LASSO and trivial:
            warnings.warn(
                f"{case.source}: algorithms.{grid.key}.alpha = "
                f"{', '.join(f'{a:g}' for a in trivial)}: at alpha >= 1 (tau >= ||A^* y||_inf) "
                f"the LASSO solution is x = 0, so {grid.name} stops at once and counts as "
                "solved; these cells are marked trivial in the report (use alpha < 1)",
                CaseWarning, stacklevel=3)


def load_case(path: str | os.PathLike[str]) -> Case:
    """Read and validate the case file at ``path``; its name is the file's stem."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InvalidCase(f"{p}: no such case file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InvalidCase(f"{p}: cannot read the case file ({exc})") from None
    return parse_case(text, name=p.stem, source=str(p), base_dir=p.resolve().parent)


def _source_checkout() -> Path:
    """The folder holding the package's source tree (the repository, for an editable install)."""
    return Path(__file__).resolve().parent.parent


def find_case(arg: str | None, *, cwd: str | os.PathLike[str] = ".") -> Path:
    """The case file ``run`` means: a ``.toml`` path, or a name looked up in ``cases/``.

    No argument means ``default``. A name is looked up as ``./cases/NAME.toml``, then in
    the ``cases/`` folder of the source checkout the package runs from.
    """
    name = "default" if arg is None else arg
    direct = Path(cwd) / name
    if name.endswith(".toml") or os.sep in name or "/" in name:
        if not direct.is_file():
            raise InvalidCase(f"{name}: no such case file")
        return direct
    places = [Path(cwd) / CASES_DIR, _source_checkout() / CASES_DIR]
    for folder in places:
        candidate = folder / f"{name}.toml"
        if candidate.is_file():
            return candidate
    known = sorted({f.stem for d in places if d.is_dir() for f in d.glob("*.toml")})
    looked = ", ".join(str(d / f"{name}.toml") for d in places)
    raise InvalidCase(
        f"no case named {name!r} (looked for {looked}); "
        f"known cases: {', '.join(known) or '(none)'}"
    )
