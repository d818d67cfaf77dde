"""``python -m benchharness report RUN_DIR``: where it writes, what it prints, bad inputs."""

import pandas as pd
import pytest

from benchharness.cli import build_parser
from benchharness.store import RunFolder


def _write_run(path, make_row, *, status="complete"):
    rows = [make_row(cell_id="c0", run=path.name),
            make_row(cell_id="c1", run=path.name, seed=1, err_own=3e-9, solved=True),
            make_row(cell_id="c2", run=path.name, algorithm="fista", alpha=0.1,
                     own_truth="x_lasso", solved=False, iterations=1000)]
    folder = RunFolder(path)
    folder.write_manifest({"status": "running", "case": "hand"})
    for row in rows:
        folder.write_cell(row)
    if status == "complete":
        folder.finalize()
    folder.write_manifest({"status": status, "case": "hand"})
    return path


@pytest.fixture
def run_dir(tmp_path, make_row):
    return _write_run(tmp_path / "run", make_row)


def test_default_writes_md_and_html_into_the_run_and_prints_the_summary(cli, run_dir):
    code, out, err = cli("report", run_dir)
    assert code == 0 and err == ""
    assert (run_dir / "report.md").is_file() and (run_dir / "report.html").is_file()
    assert f"wrote {run_dir / 'report.md'}" in out and f"wrote {run_dir / 'report.html'}" in out
    lines = out.splitlines()
    assert lines[0].split()[0] == "algorithm"
    gelma = [line for line in lines if line.split()[:1] == ["gelma"]][0]
    assert gelma.split()[:3] == ["gelma", "2", "100%"]
    summary = out[:out.index("wrote ")]  # the screen summary: 80 columns, no long note
    assert max(map(len, summary.splitlines())) <= 80
    assert "shift 20 products" not in out  # the command line counts products by default
    assert "shift 20 products" in (run_dir / "report.md").read_text()


def test_one_format_into_the_run(cli, run_dir):
    code, out, _ = cli("report", run_dir, "--format", "csv")
    assert code == 0
    assert sorted(p.name for p in run_dir.glob("report.*")) == ["report.csv"]
    df = pd.read_csv(run_dir / "report.csv")
    solved = df[(df["table"] == "summary") & (df["statistic"] == "solved")]
    assert dict(zip(solved["algorithm"], solved["value"], strict=True)) == {"fista": 0.0,
                                                                           "gelma": 1.0}
    assert out.rstrip().endswith(f"wrote {run_dir / 'report.csv'}")


@pytest.mark.parametrize(("name", "marker"), [("r.html", "<!DOCTYPE html>"),
                                              ("r.tex", r"\begin{tabular}"),
                                              ("r.md", "# benchharness report: run")])
def test_out_file_format_from_its_suffix(cli, run_dir, tmp_path, name, marker):
    out_file = tmp_path / "elsewhere" / name
    code, out, _ = cli("report", run_dir, "--out", out_file, "--no-figures")
    assert code == 0 and out == f"wrote {out_file}\n"
    assert marker in out_file.read_text()
    assert not list(run_dir.glob("report.*"))  # nothing written into the run folder


def test_out_dash_prints_the_report(cli, run_dir):
    code, out, _ = cli("report", run_dir, "--out", "-", "--format", "latex")
    assert code == 0 and out.startswith("% benchharness report: run")


def test_partial_run_is_reported_with_a_note(cli, tmp_path, make_row):
    run = _write_run(tmp_path / "part", make_row, status="interrupted")
    code, out, err = cli("report", run, "--out", "-", "--no-figures")
    assert code == 0
    assert "Partial run: the manifest status is 'interrupted'" in out
    assert err.startswith("note: Partial run") and "3 cells" in err


@pytest.mark.parametrize(("argv", "message"), [
    (["report", "{tmp}/nope"], "no such run folder"),
    (["report", "{run}", "--out", "{tmp}/r.txt"], "cannot tell the report format"),
    (["report", "{run}", "--format", "pdf"], "invalid choice: 'pdf'"),
])
def test_bad_input_is_one_error_line_and_status_2(cli, run_dir, tmp_path, argv, message):
    argv = [a.format(tmp=tmp_path, run=run_dir) for a in argv]
    code, out, err = cli(*argv)
    assert code == 2 and out == ""
    assert err.startswith("error: ") and message in err and len(err.splitlines()) == 1


def test_report_is_a_listed_subcommand():
    assert "report" in build_parser().format_help()


def test_cost_flag_chooses_what_the_summary_and_profiles_count(cli, run_dir):
    code, out, _ = cli("report", run_dir, "--cost", "iterations", "--no-figures")
    assert code == 0 and "iters (sgm)" in out and "prods (sgm)" not in out
    text = (run_dir / "report.md").read_text()
    assert "shift 10 iterations" in text and "The cost is the iterations to reach ε" in text
    code, _, err = cli("report", run_dir, "--cost", "flops")
    assert code == 2 and "flops" in err
