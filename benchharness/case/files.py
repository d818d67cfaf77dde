"""Finding and reading case files: ``run NAME`` and ``run path/to/case.toml``."""

from __future__ import annotations

import os
from pathlib import Path

from ..errors import InvalidCase
from .build import parse_case
from .cells import Case

__all__ = ["CASES_DIR", "load_case", "find_case", "source_checkout"]

#: Where ``run NAME`` looks for ``NAME.toml`` (relative to the current folder, then to
#: the project's source checkout).
CASES_DIR = "cases"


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


def source_checkout() -> Path:
    """The folder holding the package's source tree (the repository, for an editable install)."""
    return Path(__file__).resolve().parents[2]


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
    places = [Path(cwd) / CASES_DIR, source_checkout() / CASES_DIR]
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

