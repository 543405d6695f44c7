"""Where a run was trained: the code's commit, the libraries' versions and the CPU.

A learning result does not repeat on another CPU or another library version, so every training
session (a start or a resume) records these in the run folder (`RunDir.record_session`), and a
resume on other code or other versions is flagged (`MixedRunWarning`): its learning curve is
then not that of one configuration.
"""

from __future__ import annotations

import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Any

from toolbox.errors import GuidewalkWarning

__all__ = ["LIBRARIES", "MixedRunWarning", "differences", "provenance"]

LIBRARIES = ("mujoco", "torch", "numpy", "gymnasium", "pin", "casadi", "scipy")
"""The packages whose versions change a run's numbers."""
_REPOSITORY = Path(__file__).resolve().parents[2]


class MixedRunWarning(GuidewalkWarning):
    """A run resumed on other code, other library versions or another CPU than it began on."""


def provenance() -> dict[str, Any]:
    """The code's commit ("+dirty" with uncommitted changes to tracked files; None outside a
    git checkout), the versions of `LIBRARIES` and Python, and the CPU's model name."""
    return {
        "commit": _commit(),
        "versions": {"python": platform.python_version(), **_versions()},
        "cpu": _cpu(),
    }


def differences(first: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """What differs between two `provenance` records, as "what: before -> now" phrases."""
    found = []
    if first.get("commit") != now.get("commit"):
        found.append(f"code {first.get('commit')} -> {now.get('commit')}")
    before, after = first.get("versions", {}), now.get("versions", {})
    for name in sorted(set(before) | set(after)):
        if before.get(name) != after.get(name):
            found.append(f"{name} {before.get(name)} -> {after.get(name)}")
    if first.get("cpu") != now.get("cpu"):
        found.append(f"CPU {first.get('cpu')} -> {now.get('cpu')}")
    return found


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", *args], cwd=_REPOSITORY, capture_output=True, text=True, timeout=10
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


def _commit() -> str | None:
    head = _git("rev-parse", "--short=12", "HEAD")
    if head is None:
        return None
    dirty = _git("status", "--porcelain", "--untracked-files=no")
    return head + ("+dirty" if dirty else "")


def _versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in LIBRARIES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.partition(":")[2].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()
