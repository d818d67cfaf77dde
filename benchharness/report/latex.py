"""The report's tables as booktabs ``tabular`` floats: a LaTeX fragment to ``\\input``."""

from __future__ import annotations

from ..tables import Table
from .model import Report

__all__ = ["render_latex", "LATEX_PACKAGES"]

_TEX_SPECIAL = {"\\": r"\textbackslash{}", "&": r"\&", "%": r"\%", "$": r"\$", "#": r"\#",
                "_": r"\_", "{": r"\{", "}": r"\}", "~": r"\textasciitilde{}",
                "^": r"\textasciicircum{}"}
_TEX_MATH = {"α": r"\alpha", "β": r"\beta", "ε": r"\varepsilon", "τ": r"\tau",
             "·": r"\cdot", "≤": r"\le", "≥": r"\ge", "∞": r"\infty", "×": r"\times",
             "ρ": r"\rho", "η": r"\eta", "λ": r"\lambda", "Δ": r"\Delta", "−": "-",
             # in text mode with the default OT1 font "|" prints as an em-dash, "<" as "¡"
             "‖": r"\|", "|": "|", "<": "<", ">": ">"}
#: Text characters without an ASCII spelling of their own.
_TEX_TEXT = {"—": "---", "–": "--", "’": "'", "‘": "`", "“": "``", "”": "''", "…": r"\dots{}"}
#: What a document needs to typeset the output of the LaTeX format (booktabs' rules).
LATEX_PACKAGES: tuple[str, ...] = ("booktabs",)


def _tex(text: str) -> str:
    """Escape text for LaTeX; Greek letters and symbols become math (adjacent ones merged)."""
    out: list[str] = []
    math: list[str] = []
    for ch in str(text).replace("||", "‖"):
        if ch in _TEX_MATH:
            math.append(_TEX_MATH[ch] + " ")
            continue
        if math:
            out.append("$" + "".join(math).rstrip() + "$")
            math = []
        if ch in _TEX_TEXT:
            out.append(_TEX_TEXT[ch])
        elif ch in _TEX_SPECIAL:
            out.append(_TEX_SPECIAL[ch])
        elif ord(ch) < 128:
            out.append(ch)
        else:  # anything else non-ASCII: its name, never a glyph pdflatex lacks
            out.append(rf"\texttt{{[U+{ord(ch):04X}]}}")
    if math:
        out.append("$" + "".join(math).rstrip() + "$")
    return "".join(out)


def _tex_table(table: Table, caption_prefix: str) -> str:
    shown = table.display()
    lines = [r"\begin{table}[htbp]", r"\centering", r"\small",
             rf"\caption{{{_tex(caption_prefix + table.title)}}}",
             rf"\begin{{tabular}}{{{'r' * shown.shape[1]}}}", r"\toprule",
             " & ".join(_tex(c) for c in shown.columns) + r" \\", r"\midrule"]
    lines += [" & ".join(_tex(v) for v in row) + r" \\" for row in shown.itertuples(index=False)]
    lines += [r"\bottomrule", r"\end{tabular}"]
    if table.note:
        lines.append(rf"\par\footnotesize {_tex(table.note)}")
    lines.append(r"\end{table}")
    return "\n".join(lines)


def render_latex(report: Report) -> str:
    packages = "".join(rf"\usepackage{{{p}}}" for p in LATEX_PACKAGES)
    lines = [f"% benchharness report: {report.run}: tables only, ASCII, for a document with "
             f"{packages} (any font encoding)"]
    if report.partial:
        lines.append(f"% {report.banner}")
    prefix = "(partial run) " if report.partial else ""
    lines += ["", *(_tex_table(t, prefix) + "\n" for t in report.tables if len(t.data))]
    return "\n".join(lines)


