import tomllib
from pathlib import Path

CASES = Path(__file__).resolve().parents[2] / "cases"


def test_list_names_families_and_every_shipped_case(cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the source checkout's cases, none of the folder's
    code, out, _ = cli("list")
    assert code == 0
    assert "\n  sparco: Sparco's problems 001-012, 902 and 903" in out
    listed = out.split("cases (python -m benchharness run NAME):\n", 1)[1]
    names = [line.split(":", 1)[0].strip() for line in listed.splitlines() if line.strip()]
    assert names == sorted(p.stem for p in CASES.glob("*.toml"))
    description = tomllib.loads((CASES / "sparco.toml").read_text())["description"]
    assert f"  sparco: {' '.join(description.split())[:40]}" in listed


def test_a_case_of_the_current_folder_comes_first(cli, tmp_path, monkeypatch):
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "mine.toml").write_text('description = "my own"\n')
    (tmp_path / "cases" / "sparco.toml").write_text('description = "shadowing"\n')
    monkeypatch.chdir(tmp_path)
    _, out, _ = cli("list")
    assert "  mine: my own\n" in out and "  sparco: shadowing\n" in out
