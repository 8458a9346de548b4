"""What ran: the uvs version and the git commit it came from, when that is known."""

from __future__ import annotations

import importlib.metadata
import json
import subprocess
from pathlib import Path
from typing import Any

DISTRIBUTION = "uvs-servo"
GIT_TIMEOUT = 5.0  # s for one git call


def provenance() -> dict[str, Any]:
    """``uvs_version``, and ``commit`` when known: from a git checkout its HEAD (and
    ``commit_dirty``: tracked files differ from it), else the commit of an install from git."""
    from uvs import __version__

    found: dict[str, Any] = {"uvs_version": __version__}
    checkout = _checkout()
    if checkout is not None:
        found["commit"] = _git(checkout, "rev-parse", "HEAD")
        changes = _git(checkout, "status", "--porcelain", "--untracked-files=no")
        if changes is not None:
            found["commit_dirty"] = changes != ""
    else:
        found["commit"] = _installed_commit()
    return {k: v for k, v in found.items() if v is not None}


def _checkout() -> Path | None:
    """The package's folder when uvs runs from its own git checkout (``<top>/src/uvs``, not a
    wheel that happens to sit inside another repository)."""
    package = Path(__file__).resolve().parents[1]
    top = _git(package, "rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() / "src" / "uvs" != package:
        return None
    return package


def _installed_commit() -> str | None:
    """The commit pip recorded for an install from a git URL (PEP 610 ``direct_url.json``)."""
    try:
        text = importlib.metadata.distribution(DISTRIBUTION).read_text("direct_url.json")
        commit = json.loads(text or "{}").get("vcs_info", {}).get("commit_id")
    except (importlib.metadata.PackageNotFoundError, ValueError, AttributeError):
        return None
    return commit if isinstance(commit, str) else None


def _git(cwd: Path, *args: str) -> str | None:
    """git's output in ``cwd`` (stripped), None when git is missing, fails or times out."""
    try:
        done = subprocess.run(
            ["git", *args], cwd=cwd, capture_output=True, text=True, timeout=GIT_TIMEOUT
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None
