"""The map's rules hold in the code: import layers and no cycles (``.importlinter``), no module
over 300 lines without a reason in its docstring, and ruff's rules (pyproject.toml) everywhere."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
RUFF = Path(sys.executable).with_name("ruff")
MAX_LINES = 300
LINTED = ["src", "tests", "bench"]
REASON = "Long because"


def test_import_contracts_are_kept() -> None:
    result = subprocess.run(
        [str(LINT_IMPORTS), "--no-logo", "--no-cache"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    if result.returncode != 0:
        pytest.fail(result.stdout[result.stdout.find("Broken contracts") :] + result.stderr)


@pytest.mark.parametrize("check", [["check"], ["format", "--check"]], ids=["lint", "format"])
def test_ruff_is_clean(check: list[str]) -> None:
    result = subprocess.run(
        [str(RUFF), *check, "--no-cache", *LINTED],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr


def _long_without_reason(path: Path) -> bool:
    text = path.read_text()
    if len(text.splitlines()) <= MAX_LINES:
        return False
    docstring = ast.get_docstring(ast.parse(text)) or ""
    return not any(line.strip().startswith(REASON) for line in docstring.splitlines())


def test_long_modules_say_why() -> None:
    offenders = [
        str(path.relative_to(ROOT))
        for path in sorted((ROOT / "src" / "uvs").rglob("*.py"))
        if _long_without_reason(path)
    ]
    assert not offenders, f"over {MAX_LINES} lines, no '{REASON} ...' in the docstring: {offenders}"


def test_the_length_rule_reads_the_docstring(tmp_path: Path) -> None:
    body = "x = 1\n" * MAX_LINES
    cases = {
        "short": ('"""A module."""\n', False),
        "plain": (f'"""A module."""\n{body}', True),
        "reasoned": (f'"""A module.\n\n{REASON} it is a table.\n"""\n{body}', False),
    }
    for name, (text, flagged) in cases.items():
        path = tmp_path / f"{name}.py"
        path.write_text(text)
        assert _long_without_reason(path) is flagged, name


LAYER_ORDER = ("ground", "perception", "safety", "core", "worlds", "adapters", "wiring", "apps")


def _design_packages() -> dict[str, str]:
    """docs/DESIGN.md's package table: package -> layer."""
    rows = {}
    for line in (ROOT / "docs" / "DESIGN.md").read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[0].startswith("`") and cells[1] in LAYER_ORDER:
            rows[cells[0].strip("`")] = cells[1]
    return rows


def _linter_layers() -> list[list[str]]:
    """The layers contract of .importlinter, lowest first, each as its package names."""
    text = (ROOT / ".importlinter").read_text()
    block = text.split("[importlinter:contract:layers]", 1)[1].split("[importlinter:", 1)[0]
    lines = block.split("layers =", 1)[1].splitlines()
    layers = []
    for line in lines:
        line = line.split(";", 1)[0].strip()
        if line:
            names = line.replace("|", " ").replace(":", " ").replace("(", " ").replace(")", " ")
            layers.append([n.removeprefix("uvs.") for n in names.split()])
    return layers[::-1]


def test_the_design_map_names_every_package_and_matches_the_import_layers() -> None:
    design = _design_packages()
    on_disk = {
        p.stem if p.is_file() else p.name
        for p in (ROOT / "src" / "uvs").iterdir()
        if (p.suffix == ".py" and p.stem not in ("__init__", "__main__"))
        or (p / "__init__.py").is_file()
    }
    assert set(design) == on_disk, "docs/DESIGN.md's package table is out of date"
    ranks = [
        {LAYER_ORDER.index(design[name]) for name in layer if name in design}
        for layer in _linter_layers()
    ]
    flat = [r for layer in ranks for r in sorted(layer)]
    assert flat == sorted(flat), "DESIGN.md's layers and .importlinter's disagree"
    linted = {name for layer in _linter_layers() for name in layer}
    assert set(design) <= linted, "every package is in the layers contract"
