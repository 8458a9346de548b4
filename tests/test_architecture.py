"""The map's rules hold in the code: import layers and no cycles (``.importlinter``), and no
module over 300 lines without a reason in its docstring."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
LINT_IMPORTS = Path(sys.executable).with_name("lint-imports")
MAX_LINES = 300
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
