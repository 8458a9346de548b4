"""The wheel is the product: what it holds, how it installs, and what a user calls on it.

The examples ship as package data and are found by name, ``uvs config show`` prints what
``--config`` reads back, ``python -m uvs`` and ``uvs.run`` work, and every install profile has
one OpenCV wheel. ``.ci/run`` installs the built wheel outside the checkout and runs it.
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from email.parser import Parser
from importlib.metadata import distributions
from pathlib import Path

import pytest
from conftest import require

import uvs
from uvs.cli.main import main
from uvs.errors import ConfigError
from uvs.runs import examples
from uvs.runs.config import RunConfig, load_config, parse_overrides

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())
OPENCV = re.compile(r"^opencv[-_a-z]*", re.IGNORECASE)


def _opencv(requirements: list[str]) -> list[str]:
    return [m.group(0).lower() for r in requirements if (m := OPENCV.match(r))]


def test_one_opencv_wheel_in_every_profile() -> None:
    """Both OpenCV wheels fill one cv2 folder: the base has none, each profile exactly one."""
    project = PYPROJECT["project"]
    extras = project["optional-dependencies"]
    assert _opencv(project["dependencies"]) == []
    assert _opencv(extras["headless"]) == ["opencv-contrib-python-headless"]
    assert _opencv(extras["gui"]) == ["opencv-contrib-python"]
    assert [name for name, reqs in extras.items() if _opencv(reqs)] == ["headless", "gui"]
    profiles = re.search(r"declare -A EXTRAS=\((.*)\)", (ROOT / "dev.sh").read_text()).group(1)
    for profile, chosen in re.findall(r'\[(\w+)\]="([^"]*)"', profiles):
        assert len({"headless", "gui"} & set(chosen.split(","))) == 1, profile
    ci = re.findall(r'install -q "\$wheel\[([^\]]*)\]"', (ROOT / ".ci" / "run").read_text())
    assert [len({"headless", "gui"} & set(c.split(","))) for c in ci] == [1]
    installed = {d.metadata["Name"].lower() for d in distributions() if OPENCV.match(d.name)}
    assert len(installed) == 1, f"{sorted(installed)}: run ./dev.sh test to reinstall"


def _wheel(tmp_path: Path) -> zipfile.ZipFile:
    """The wheel built from a copy of the sources (the checkout stays clean)."""
    tree = tmp_path / "tree"
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    shutil.copytree(ROOT / "src", tree / "src", ignore=ignore)
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, tree)
    subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
        + ["-w", str(tmp_path / "dist"), str(tree)],
        check=True,
        timeout=300,
    )
    (wheel,) = (tmp_path / "dist").glob("uvs_servo-*.whl")
    return zipfile.ZipFile(wheel)


def test_the_wheel_holds_what_the_help_points_to(tmp_path: Path) -> None:
    wheel = _wheel(tmp_path)
    names = set(wheel.namelist())
    shipped = {f"uvs/examples/{n}.toml" for n in examples.names()}
    assert shipped and shipped <= names
    assert {"uvs/__main__.py", "uvs/py.typed", "uvs/cli/config.py"} <= names
    assert not (ROOT / "examples").exists()  # one copy: src/uvs/examples/
    (meta,) = [n for n in names if n.endswith(".dist-info/METADATA")]
    metadata = Parser().parsestr(wheel.read(meta).decode())
    assert metadata["Name"] == "uvs-servo" and metadata["Version"] == uvs.__version__
    classifiers = metadata.get_all("Classifier")
    assert "Typing :: Typed" in classifiers and "Programming Language :: Python :: 3" in classifiers
    assert metadata.get_all("Project-URL") is None  # no address this repository cannot know
    assert _opencv([r for r in metadata.get_all("Requires-Dist") if "extra ==" not in r]) == []


def test_examples_are_found_by_name_and_a_path_comes_first(tmp_path: Path, monkeypatch) -> None:
    assert set(examples.names(grids=False)) == {"wam_2dof", "wam_3dof", "wam_3dof_ros"}
    assert examples.names(grids=True) == ["grid_alpha_solver", "grid_step_time"]
    for text in ("wam_3dof", "wam_3dof.toml"):
        assert examples.find(text) == examples.FOLDER / "wam_3dof.toml"
    monkeypatch.chdir(tmp_path)
    (tmp_path / "wam_3dof").write_text('world = "geometric"\n')
    assert examples.find("wam_3dof") == Path("wam_3dof")  # a file there is what was meant
    for text in ("wam_9dof", "sub/wam_3dof", "wam_3dof.yaml"):
        with pytest.raises(ConfigError, match="no such file, and no example of that name"):
            examples.find(text)


@pytest.mark.parametrize(
    ("config", "sets"),
    [
        (None, []),
        ("wam_2dof", []),
        ("wam_3dof", ["servo.alpha=0.3", "arm.active_joints=[1, 2, 4]"]),
        (
            "wam_3dof_ros",
            ["ros.region=[300.5, 200]", "target=[320, 240, 0.8]", 'recording.out=a "dir"'],
        ),
    ],
)
def test_config_show_is_what_config_reads_back(
    tmp_path: Path, capsys: pytest.CaptureFixture, config: str | None, sets: list[str]
) -> None:
    args = ["config", "show"] + (["--config", config] if config else [])
    assert main(args + [f"--set={s}" for s in sets]) == 0
    shown = capsys.readouterr().out
    path = tmp_path / "shown.toml"
    path.write_text(shown)
    expected = load_config(config, parse_overrides(sets))
    assert load_config(path) == expected
    assert main(["config", "show", "--config", str(path)]) == 0
    assert capsys.readouterr().out == shown  # and printed again, the same text
    assert "# pick the region and target in a window" in shown  # the fields say what they are


def test_config_show_refuses_a_bad_field(capsys: pytest.CaptureFixture) -> None:
    assert main(["config", "show", "--set", "servo.alpha=7"]) == 2
    assert "servo.alpha" in capsys.readouterr().err


def test_python_dash_m_uvs_is_the_command() -> None:
    done = subprocess.run(
        [sys.executable, "-m", "uvs", "config", "list"], capture_output=True, text=True, timeout=60
    )
    assert done.returncode == 0
    assert [line.split()[0] for line in done.stdout.splitlines()] == examples.names()
    version = subprocess.run([sys.executable, "-m", "uvs", "--version"], capture_output=True)
    assert version.stdout.decode().split() == ["uvs", uvs.__version__]


def test_import_uvs_is_light_and_exports_run() -> None:
    probe = (
        "import json, sys, uvs\n"
        "heavy = sorted(set(sys.modules) & {'numpy', 'pydantic', 'cv2', 'mujoco'})\n"
        "print(json.dumps([heavy, 'run' in dir(uvs), uvs.run.__module__]))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    assert json.loads(done.stdout) == [[], True, "uvs.runs.api"]
    with pytest.raises(AttributeError):
        uvs.no_such_name  # noqa: B018


def test_uvs_run_builds_executes_and_writes_the_folder(tmp_path: Path) -> None:
    config = uvs.RunConfig(world="geometric", scene="2dof", seed=3)
    record = uvs.run(config, out=tmp_path / "runs", overrides={"servo": {"max_steps": 40}})
    assert record.folder.parent == tmp_path / "runs"
    summary = json.loads((record.folder / "summary.json").read_text())
    assert summary == record.summary
    assert record.success and record.outcome == "reached" and summary["seed"] == 3
    assert summary["config"]["servo"]["max_steps"] == 40
    steps = (record.folder / "steps.jsonl").read_text().splitlines()
    assert len(steps) >= summary["steps"] > 0


def test_uvs_run_refuses_bad_input_before_anything_is_made(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('world = "moon"\n')
    with pytest.raises(ConfigError, match="world"):
        uvs.run(bad, out=tmp_path / "runs")
    with pytest.raises(ConfigError, match="servo.alpha"):
        uvs.run(
            RunConfig(world="geometric"), out=tmp_path / "runs", overrides={"servo": {"alpha": 9}}
        )
    assert not (tmp_path / "runs").exists()


def test_the_ros1_package_names_the_pypi_project() -> None:
    for name in ("package.xml", "launch/uvs.launch"):
        text = (ROOT / "ros" / "uvs_ros" / name).read_text()
        assert "uvs-servo" in text and not re.search(r"pip install '?uvs\b(?!-)", text), name


def test_the_docs_name_shipped_examples_and_existing_benchmarks() -> None:
    readme = (ROOT / "README.md").read_text()
    named = set(re.findall(r"--config ([A-Za-z0-9_]+)\b(?!\.toml)", readme))
    assert {"wam_3dof", "wam_3dof_ros", "grid_alpha_solver"} <= named
    assert named - {"my_run", "NAME"} <= set(examples.names())
    assert "docs/benchmarks.md" in readme and "examples/" not in readme.replace("uvs/examples/", "")
    benchmarks = (ROOT / "docs" / "benchmarks.md").read_text()
    scripts = set(re.findall(r"bench/(\w+\.py)", benchmarks))
    assert scripts and all((ROOT / "bench" / s).is_file() for s in scripts)


@pytest.mark.slow
def test_the_readmes_python_example_runs_as_written(tmp_path: Path) -> None:
    require("mujoco")
    readme = (ROOT / "README.md").read_text()
    example = re.search(r"## Python API.*?```python\n(.*?)```", readme, re.S).group(1)
    done = subprocess.run(
        [sys.executable, "-c", example], cwd=tmp_path, capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.split()[:2] == ["reached", "reached"]
    assert len(list((tmp_path / "runs").iterdir())) == 2


def test_without_opencv_a_command_names_both_installs() -> None:
    """The base install has no OpenCV (one of the two extras brings it)."""
    probe = (
        "import sys\nsys.modules['cv2'] = None  # as in a base install\n"
        "from uvs.cli.main import main\nsys.exit(main(['config', 'show']))"
    )
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "'uvs-servo[headless]'" in lines[0] and "'uvs-servo[gui]'" in lines[0]
