"""What the ``uvs`` command prints: the progress (a bar per phase on a terminal, plain lines
elsewhere), ``-v``/``-q`` on every subcommand (the ``uvs`` loggers only), one line naming the
install when an optional module is missing, help defaults shown once."""

from __future__ import annotations

import io
import logging
import subprocess
import sys
from pathlib import Path

import pytest

from uvs.cli.main import build_parser, use_log_level
from uvs.cli.progress import Progress
from uvs.runs.build import build
from uvs.runs.config import RunConfig


def uvs(*argv: str, shim: str = "", timeout: float = 600.0) -> subprocess.CompletedProcess:
    """``uvs argv`` in a new interpreter, after ``shim`` (e.g. hiding a module)."""
    code = f"import sys\n{shim}\nfrom uvs.cli.main import main\nsys.exit(main(sys.argv[1:]))"
    return subprocess.run(
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, timeout=timeout
    )


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def geometric_run():
    return build(RunConfig(world="geometric", seed=3, servo={"max_steps": 40}))


def test_on_a_terminal_each_phase_has_a_bar_that_stays(capsys: pytest.CaptureFixture) -> None:
    terminal = Terminal()
    with geometric_run() as run:
        progress = Progress(run.config.servo.max_steps, terminal)
        result = run.execute([progress])
        progress.close()
    steps, motions = result.servo.steps, 3 * len(run.arm.joint_names)  # +-delta and back, each
    shown = terminal.getvalue()
    final = [frame for frame in shown.split("\r") if frame.strip()]
    assert any(f.startswith("exploring: 100%") and f"{motions}/{motions}" in f for f in final)
    assert final[-1].startswith("servo:") and f"{steps}/40" in final[-1]
    assert shown.endswith("\n")  # left on screen, not cleared
    lines = capsys.readouterr().out.splitlines()  # the step lines
    assert len([line for line in lines if line.startswith("step ")]) >= steps


def test_off_a_terminal_a_plain_line_opens_each_phase(capsys: pytest.CaptureFixture) -> None:
    log = io.StringIO()  # a file: no bar
    with geometric_run() as run:
        progress = Progress(run.config.servo.max_steps, log)
        run.execute([progress])
        progress.close()
    assert log.getvalue() == ""
    out = capsys.readouterr().out.splitlines()
    motions = 3 * len(run.arm.joint_names)
    assert out[0] == f"exploring: {motions} motions"
    assert out[1] == "servo: 40 steps at most"
    assert all(line.startswith("step ") for line in out[2:])


@pytest.mark.parametrize(
    "argv",
    [
        ["-v", "demo"],
        ["demo", "-v"],
        ["ros", "servo", "--verbose"],
        ["ros", "-v", "up"],
        ["experiment", "model", "-v"],
        ["sim", "-v"],
    ],
)
def test_verbose_goes_before_or_after_any_subcommand(argv: list[str]) -> None:
    assert build_parser(argv).parse_args(argv).log_level == "debug"
    quiet = [a.replace("--verbose", "-q").replace("-v", "-q") for a in argv]
    assert build_parser(quiet).parse_args(quiet).log_level == "quiet"


def test_verbose_and_quiet_exclude_each_other(capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as exc:
        build_parser(["demo"]).parse_args(["demo", "-v", "-q"])
    assert exc.value.code == 2


@pytest.fixture
def uvs_logger():
    logger = logging.getLogger("uvs")
    level, handlers = logger.level, list(logger.handlers)
    yield logger
    logger.setLevel(level)
    logger.handlers[:] = handlers


def test_the_level_is_the_uvs_loggers_only(uvs_logger: logging.Logger) -> None:
    root = logging.getLogger().level
    use_log_level("debug")
    use_log_level("debug")  # twice (main called again in one process): one handler
    assert uvs_logger.level == logging.DEBUG
    assert len([h for h in uvs_logger.handlers if getattr(h, "uvs_cli", False)]) == 1
    assert logging.getLogger().level == root
    assert logging.getLogger("matplotlib").getEffectiveLevel() == root
    use_log_level("quiet")
    assert uvs_logger.level == logging.ERROR
    use_log_level(None)
    assert uvs_logger.level == logging.WARNING


def test_verbose_demo_logs_uvs_debug_and_no_other_librarys(tmp_path: Path) -> None:
    done = uvs("demo", "--world", "geometric", "--headless", "--out", str(tmp_path), "-v")
    assert done.returncode == 0, done.stderr
    lines = done.stderr.splitlines()
    assert any(line.startswith("DEBUG uvs.control.servo: step 1 ") for line in lines)
    assert all(" uvs." in line for line in lines if line.startswith("DEBUG")), lines[:5]
    assert "\r" not in done.stderr  # no bar in a pipe
    assert "servo: 100 steps at most" in done.stdout


HIDE = "sys.modules[{name!r}] = None  # import {name} fails: not installed"
NO_HIGHGUI = "import cv2\ncv2.getBuildInformation = lambda: 'GUI: NONE'"


@pytest.mark.parametrize(
    ("argv", "shim", "extra"),
    [
        (["demo", "--headless"], HIDE.format(name="mujoco"), "sim"),
        (["sim", "--frames", "1"], HIDE.format(name="mujoco"), "sim"),
        (["sim", "--frames", "1"], HIDE.format(name="cv2"), "headless"),
        (
            ["experiment", "model", "--world", "mujoco", "--episodes", "1"],
            HIDE.format(name="mujoco"),
            "sim",
        ),
        (
            ["experiment", "model", "--ray", "local", "--episodes", "1"],
            HIDE.format(name="ray"),
            "scale",
        ),
        (["ros2", "servo"], HIDE.format(name="rclpy"), "ros2"),
        (["demo", "--gui"], NO_HIGHGUI, "gui"),
    ],
    ids=[
        "demo-mujoco",
        "sim-mujoco",
        "sim-cv2",
        "experiment-mujoco",
        "experiment-ray",
        "ros2-rclpy",
        "gui",
    ],
)
def test_a_missing_extra_is_one_line_naming_its_install(
    tmp_path: Path, argv: list[str], shim: str, extra: str
) -> None:
    out = ["--out", str(tmp_path / ("x.mp4" if argv[0] == "sim" else "runs"))]
    done = uvs(*argv, *(out if argv[0] in ("demo", "sim") else []), shim=shim)
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.splitlines()) == 1, done.stderr
    assert f"pip install 'uvs-servo[{extra}]'" in done.stderr
    assert not list(tmp_path.rglob("*.mp4"))  # nothing ran


def test_help_shows_each_default_once_and_none_for_a_switch() -> None:
    done = uvs("ros", "up", "--help")
    assert done.returncode == 0
    text = " ".join(done.stdout.split())  # unwrapped
    assert "--no-servo master + sim only --out" in text
    assert "(default: runs) --real-time" in text
    assert "default: True" not in text and "default: None" not in text
    assert "--port PORT master port (0: a free one) (default: 11311)" in text
