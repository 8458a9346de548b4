"""uvs as an installed package: one version, a light ``uvs --help``, data files in the wheel."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tomllib
from importlib.metadata import version
from pathlib import Path, PurePosixPath

import pytest

import uvs
from uvs.cli import experiment, main

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
UVS = Path(sys.executable).with_name("uvs")
HEAVY = ("matplotlib", "torch", "mujoco", "cv2", "rospy")


def test_one_version_everywhere() -> None:
    printed = subprocess.run([UVS, "--version"], capture_output=True, text=True, check=True)
    assert printed.stdout.split() == ["uvs", uvs.__version__]
    assert version("uvs-servo") == uvs.__version__


def test_top_level_help_imports_no_heavy_module() -> None:
    probe = (
        "import json, sys\n"
        "from uvs.cli.main import main\n"
        "try:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
        f"print(json.dumps(sorted(set(sys.modules) & set({HEAVY!r}))), file=sys.stderr)"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert "demo" in done.stdout and "dynamics" in done.stdout
    assert json.loads(done.stderr) == []


@pytest.mark.parametrize("name", list(main.COMMANDS))
def test_command_table_matches_the_modules(name: str) -> None:
    """The top-level help is the same with the module's own parser as with the table's line."""
    assert main.build_parser([name]).format_help() == main.build_parser([]).format_help()


def test_experiment_names_match_the_library() -> None:
    from uvs.experiments.episode import WORLDS
    from uvs.experiments.tables import EXPERIMENTS

    assert sorted(experiment.EXPERIMENTS) == sorted(EXPERIMENTS)
    assert experiment.WORLDS == WORLDS


def test_package_data_globs_match_every_data_file() -> None:
    """Every non-Python file under src/uvs matches a package-data glob, so the wheel holds it."""
    package_data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    globs = [
        PurePosixPath(*package.split("."), pattern)
        for package, patterns in package_data["package-data"].items()
        for pattern in patterns
    ]
    data = [
        PurePosixPath(p.relative_to(SRC).as_posix())
        for p in (SRC / "uvs").rglob("*")
        if p.is_file() and p.suffix not in (".py", ".pyc")
    ]
    assert {p.suffix for p in data} >= {".msg", ".srv"}
    assert [p for p in data if not any(p.match(str(glob)) for glob in globs)] == []


def test_missing_dependency_skips_and_fails_under_ci(tmp_path: Path) -> None:
    shutil.copy(ROOT / "tests" / "conftest.py", tmp_path)
    (tmp_path / "test_probe.py").write_text(
        "from conftest import missing_dependency, needs, require\n"
        "import pytest\n"
        "require('no_such_module_for_uvs')\n"
    )
    (tmp_path / "test_marks.py").write_text(
        "import pytest\nfrom conftest import missing_dependency, needs\n"
        "@needs('a tool')\ndef test_marked(): pass\n"
        "def test_inline(): missing_dependency('a library')\n"
        "def test_other(): pytest.skip('not about a dependency')\n"
    )

    def run(ci: str, *files: str) -> subprocess.CompletedProcess:
        env = {**os.environ, "CI": ci}
        argv = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *files]
        return subprocess.run(argv, cwd=tmp_path, env=env, capture_output=True, text=True)

    assert run("", "test_probe.py", "test_marks.py").returncode == 0
    marks = run("true", "test_marks.py")
    assert marks.returncode == 1
    assert "1 failed, 1 skipped, 1 error" in marks.stdout  # the mark fails in setup: an error
    probe = run("true", "test_probe.py")
    assert probe.returncode != 0 and "CI=true: missing dependency: no_such_module" in probe.stdout
