"""From the raw schema to the validated case: sweeps, family parameters, algorithm grids.

:func:`parse_case` validates a TOML text with :mod:`.schema`, then builds each
``[[instances]]`` table's configurations and each ``[algorithms.KEY]`` table's grids,
checking what the schema cannot (a family's parameters, a method's settings, data
paths, repeated cells); every problem becomes one :class:`InvalidCase` line that names
the file and the key.
"""

from __future__ import annotations

import json
import os
import tomllib
import warnings
from collections.abc import Mapping
from itertools import product
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from ..errors import BenchharnessError, CaseWarning, InvalidCase
from ..vocabulary import Objective
from .cells import (
    DEFAULT_POINT,
    AlgorithmGrid,
    Case,
    Cell,
    InstanceGroup,
    InstanceSpec,
    TruthTable,
    canonical,
    is_path_param,
)
from .schema import (
    AlgorithmModel,
    BadKey,
    CaseModel,
    InstanceModel,
    key_path,
    like_default,
    validation_message,
)

__all__ = ["parse_case"]


def _plain(value: Any) -> Any:
    """Defaults as TOML would give them: tuples become lists."""
    return json.loads(json.dumps(value))



def _expand_sweep(loc: str, family: Any, fixed: Mapping[str, Any],
                  sweep: Mapping[str, list[Any]]) -> list[dict[str, Any]]:
    """The product over the sweep's keys; a key ``"m, n"`` couples parameters as tuples."""
    axes: list[list[dict[str, Any]]] = []
    taken = set(fixed)
    for key, values in sweep.items():
        where = f"{loc}.sweep.{key_path([key])}"
        names = [s.strip() for s in key.split(",")]
        if not all(names):
            raise BadKey(where, "a coupled key lists names separated by commas, e.g. \"m, n\"")
        for name in names:
            if name not in family.params:
                raise BadKey(where, f"family {family.name!r} has no parameter {name!r}; "
                                  f"its parameters: {', '.join(family.params)}")
            if name in taken:
                raise BadKey(where, f"parameter {name!r} is set twice (fixed or in another key)")
            taken.add(name)
        if not values:
            raise BadKey(where, "empty grid: give at least one value")
        axis = []
        for i, v in enumerate(values):
            if len(names) > 1:
                if not isinstance(v, list) or len(v) != len(names):
                    raise BadKey(f"{where}[{i}]", f"must be a list of {len(names)} values "
                                                f"({', '.join(names)}), got {v!r}")
                point = dict(zip(names, v, strict=True))
            else:
                point = {names[0]: v}
            axis.append({k: like_default(f"{where}[{i}]", val, family.params[k])
                         for k, val in point.items()})
        axes.append(axis)
    return [dict(fixed, **{k: v for p in combo for k, v in p.items()})
            for combo in product(*axes)]


def _check_paths(loc: str, params: Mapping[str, Any], base_dir: Path) -> None:
    for key, value in params.items():
        if is_path_param(key):
            if not isinstance(value, str) or not value:
                raise BadKey(f"{loc}.{key}", f"must be a file path, got {value!r}")
            path = base_dir / os.path.expanduser(value)
            if path.is_dir():
                raise BadKey(f"{loc}.{key}", f"{path} is a folder, not a data file")
            if not path.is_file():
                raise BadKey(f"{loc}.{key}", f"no such data file: {path}")


def _group(i: int, raw: InstanceModel, case: CaseModel, base_dir: Path) -> InstanceGroup:
    from .. import instances

    loc = f"instances[{i}]"
    try:
        family = instances.get(raw.family)
    except BenchharnessError as exc:
        raise BadKey(f"{loc}.family", str(exc)) from None
    fixed: dict[str, Any] = {}
    for key, value in (raw.model_extra or {}).items():
        if key not in family.params:
            raise BadKey(f"{loc}.{key}", f"family {family.name!r} has no parameter {key!r}; its "
                                       f"parameters: {', '.join(family.params) or '(none)'}")
        fixed[key] = like_default(f"{loc}.{key}", value, family.params[key])
    points = _expand_sweep(loc, family, fixed, raw.sweep)
    defaults = _plain(family.params)
    specs = []
    for params in points:
        _check_paths(loc, params, base_dir)
        try:  # a dense matrix that cannot fit in memory: refused here, not mid-run
            instances.check_fits(family.name, {**defaults, **params})
        except BenchharnessError as exc:
            raise BadKey(loc, str(exc)) from None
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
        raise BadKey(f"{loc}.sigma", "sigma is in units of the noise's expected norm, and "
                                   "this table has no noise: give beta > 0, or noise_norm "
                                   "(the norm of the noise already in the file's y)")
    chosen = None
    if raw.algorithms is not None:
        unknown = [k for k in raw.algorithms if k not in case.algorithms]
        if unknown:
            raise BadKey(f"{loc}.algorithms", f"no algorithm table {unknown[0]!r} in the case; "
                                            f"its tables: {', '.join(case.algorithms)}")
        chosen = tuple(raw.algorithms)
    return InstanceGroup(tuple(specs), seeds, betas, chosen, tuple(sigmas), raw.noise_norm)


def _algorithm(key: str, raw: AlgorithmModel, case: CaseModel) -> list[AlgorithmGrid]:
    """The grids of one ``[algorithms.KEY]`` table: one per point of its settings sweep.

    A list given for a setting whose default is not a list is a sweep (``dt = [0.5,
    0.9]``); several sweeps expand to their product, like alpha into cells. The value
    ``"default"`` in a sweep leaves the setting out (the method's own default), so a
    sweep can hold the default it is compared with: ``dt = ["default", 0.5, 0.9]``.
    """
    from .. import algorithms

    loc = key_path(["algorithms", key])
    ref = raw.function if raw.function is not None else key
    try:
        spec = algorithms.get(ref)
    except (BenchharnessError, ImportError, AttributeError) as exc:
        raise BadKey(loc if raw.function is None else f"{loc}.function", str(exc)) from None
    settings = dict(raw.model_extra or {})
    try:
        spec.check_settings(settings)
    except BenchharnessError as exc:
        raise BadKey(f"{loc}.{sorted(set(settings) - set(spec.settings))[0]}", str(exc)) from None
    known = spec.settings
    axes: list[list[tuple[str, Any]]] = []
    swept: list[str] = []
    for name, value in sorted(settings.items()):
        default = known.get(name)
        if isinstance(value, list) and not isinstance(default, (list, tuple)):
            if not value:
                raise BadKey(f"{loc}.{name}", "empty sweep: give at least one value")
            points = [v if v == DEFAULT_POINT else like_default(f"{loc}.{name}[{i}]", v, default)
                      for i, v in enumerate(value)]
            if len({canonical(v) for v in points}) != len(points):
                raise BadKey(f"{loc}.{name}", f"repeats a value: {value!r}")
            axes.append([(name, v) for v in points])
            swept.append(name)
        else:
            axes.append([(name, like_default(f"{loc}.{name}", value, default))])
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
            raise BadKey(key_path(["algorithms", grid.function]),
                       f"algorithm {grid.name!r} is already in the case (as {other!r}); give a "
                       f"variant a key of its own and set function = {grid.function!r}")
    seen: dict[str, Cell] = {}
    for cell in case.cells():
        twin = seen.setdefault(cell.cell_id, cell)
        if twin is cell:
            continue
        if twin.algorithm.name != cell.algorithm.name:
            raise BadKey(key_path(["algorithms", cell.algorithm.name]),
                       f"repeats algorithms.{twin.algorithm.name} (the same function, "
                       f"settings and alpha {cell.alpha:g}): give it other settings")
        raise BadKey(cell.instance.where, f"repeats a cell of {twin.instance.where}: "
                                        f"{cell.label}")


def parse_case(text: str, *, name: str, source: str, base_dir: str | os.PathLike[str]) -> Case:
    """Validate the TOML ``text`` of a case; ``source`` names it in messages."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InvalidCase(f"{source}: malformed TOML: {exc}") from None
    try:
        raw = CaseModel.model_validate(data)
    except ValidationError as exc:
        raise InvalidCase(f"{source}: {validation_message(exc)}") from None
    base = Path(base_dir)
    try:
        groups = tuple(_group(i, g, raw, base) for i, g in enumerate(raw.instances))
        if raw.sigma and not any(g.sigmas_at(b) != (None,) for g in groups for b in g.betas):
            raise BadKey("sigma", "sigma is in units of the noise's expected norm, and no "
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
            truth=TruthTable(
                time_limit=raw.truth.time_limit,
                cache=None if cache is None else str(base / os.path.expanduser(cache)),
            ),
            compare=dict(raw.compare),
        )
        _check_unique(case)
    except BadKey as exc:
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
