"""The shipped policies: trained runs' best policies that come with the package.

Each lives in `PRETRAINED`/<robot>/<model>/ (e.g. rl/pretrained/infant-planar/p+or/), a run
folder cut down to what acting and the figures need: the run's config.json, provenance.json
and progress.csv, and its best policy as best_policy.pt, the actor alone (`Policy.save`, a few
tens of KB). Being run folders, they are evaluated, viewed and plotted as runs are
(`guidewalk evaluate --pretrained NAME`), and a run fine-tuned from one names it
(`guidewalk train --init NAME`). PRETRAINED/README.md lists them with their figures.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from rl.learning.policy import Policy
from rl.learning.run_dir import RunDir
from toolbox.errors import GuidewalkError

__all__ = [
    "PRETRAINED",
    "SHIPPED_FILES",
    "UnknownPolicyError",
    "pretrained",
    "pretrained_names",
    "ship",
]

PRETRAINED = Path(__file__).resolve().parents[1] / "pretrained"
"""The folder of the shipped policies (package data)."""
SHIPPED_FILES = (RunDir.CONFIG, RunDir.PROVENANCE, RunDir.PROGRESS)
"""The files of a run that a shipped policy keeps beside its best_policy.pt."""


class UnknownPolicyError(GuidewalkError):
    """A shipped policy's name that no folder of `PRETRAINED` has."""


def pretrained_names() -> list[str]:
    """The shipped policies' names, "<robot>/<model>", sorted."""
    return sorted(
        f"{folder.parent.name}/{folder.name}"
        for folder in PRETRAINED.glob("*/*")
        if (folder / RunDir.BEST_POLICY).exists()
    )


def pretrained(name: str) -> Path:
    """The folder of the shipped policy `name` (e.g. "infant-planar/p+or")."""
    if name not in pretrained_names():
        raise UnknownPolicyError(
            f"no shipped policy {name!r}; shipped: {', '.join(pretrained_names()) or 'none'}"
        )
    return PRETRAINED / name


def ship(run: str | Path, dest: str | Path) -> Path:
    """Make `dest` a shipped policy of the run in `run`: its best policy's actor and
    `SHIPPED_FILES`; returns `dest`."""
    source, dest = RunDir(run), Path(dest)
    policy, _ = source.load_policy(best=True)
    if not isinstance(policy, Policy):
        raise GuidewalkError(f"{source.path} is a Stable-Baselines3 run: only DDPG's ship")
    dest.mkdir(parents=True, exist_ok=True)
    policy.save(dest / RunDir.BEST_POLICY)
    for name in SHIPPED_FILES:
        shutil.copyfile(source / name, dest / name)
    return dest
