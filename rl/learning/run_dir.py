"""The run folder: the one module that knows its files.

A run folder holds

| file                 | what                                                                   |
| -------------------- | ---------------------------------------------------------------------- |
| `config.json`        | the resolved `TrainConfig` (`guidewalk train --config` takes it back)    |
| `provenance.json`    | per training session (start, resumes): step, code commit, library        |
|                      | versions, CPU (`rl.learning.provenance`); a fine-tuned run's first one   |
|                      | the policy it started from (`rl.learning.fine_tuning`)                   |
| `progress.csv`       | one row per iteration: the unassisted evaluation, assistance (and the   |
|                      | stepping guide's share, `rl.learning.guide`), returns                    |
| `schedule_log.json`  | the assistance schedule's decisions                                      |
| `checkpoint.pt`      | everything a resume needs but the replay buffer's transitions, as      |
|                      | tensors and plain data (`torch.save`, read with `weights_only=True`:   |
|                      | loading it runs no code), and the replay segments it needs             |
| `replay/`            | the replay buffer's transitions, a segment file of those added since   |
|                      | the checkpoint before per checkpoint (`rl.learning.replay_log`)          |
| `policy.pt`          | the final policy                                                         |
| `best_policy.pt`     | the policy of the best multi-start unassisted evaluation so far; when   |
|                      | training ends, the best of the top candidates from more starts           |
| `selection.json`     | that final selection: each candidate's step and both evaluations          |
| `policy.zip`,        | a Stable-Baselines3 or sb3-contrib run's (TD3, SAC, CrossQ:             |
| `best_policy.zip`    | `rl.learning.sb3_baseline`) instead of the two above                     |
| `tensorboard/`       | TensorBoard scalars                                                      |

A shipped policy (`rl.learning.pretrained`) is such a folder cut down to config.json,
provenance.json, progress.csv and best_policy.pt.

Runs of several seeds trained together (`guidewalk train --seeds`) each have such a folder,
OUT/seed<S> (`RunDir.seed_folder`).

A folder that already holds a run is never written into by a new run: `RunDir.create` refuses
unless asked to overwrite, and then clears the run's files first, so what is left never mixes
two runs.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from rl.learning.config import TrainConfig
from rl.learning.policy import Policy
from rl.learning.provenance import differences, provenance
from toolbox.errors import GuidewalkError

__all__ = ["CHECKPOINT_FORMAT", "CheckpointError", "RunDir", "RunExistsError", "SB3Policy"]

CHECKPOINT_FORMAT = 3
"""Version 1 pickled the live environment and agent (checkpoint.pkl); 2 held data only, the
whole replay buffer too; 3 holds the buffer's transitions in replay/."""
PROGRESS_FIELDS = (
    "step",
    "eval_return",
    "eval_distance",
    "eval_fell",
    "eval_success",
    "eval_band_failed",
    "assistance",
    "x",
    "guide_share",
    "train_return",
    "episodes",
    "steps_per_s",
    "wall_time",
)


class SB3Policy:
    """A saved Stable-Baselines3 (or sb3-contrib) policy behind the `predict` of guidewalk's
    agents.

    Parameters
    ----------
    path
        Its policy.zip or best_policy.zip.
    learner
        What its run's config.json says as "learner": which algorithm's class loads it
        (`rl.learning.sb3_baseline.ALGORITHMS`).
    """

    def __init__(self, path: str | Path, learner: str = "sb3-td3") -> None:
        from rl.learning.sb3_baseline import algorithm_of  # which imports this module

        algorithm = algorithm_of(learner)
        if algorithm is None:
            raise ValueError(f"{learner!r} is not a Stable-Baselines3 learner")
        self.model = algorithm.load_class().load(path, device="cpu")

    def predict(self, obs: Any, deterministic: bool = True) -> tuple[np.ndarray, None]:
        """(action, None), deterministic as guidewalk's agents' (exploration is training's);
        the library's `predict` puts the policy in eval mode (CrossQ's batch statistics)."""
        return self.model.predict(obs, deterministic=True)[0], None


class CheckpointError(GuidewalkError):
    """A checkpoint or policy that cannot be read, or belongs to another run's configuration."""


class RunExistsError(GuidewalkError):
    """A new run asked to write into a folder that holds one."""


class RunDir:
    """A run folder (see the module docstring)."""

    CONFIG = "config.json"
    PROVENANCE = "provenance.json"
    PROGRESS = "progress.csv"
    SCHEDULE_LOG = "schedule_log.json"
    CHECKPOINT = "checkpoint.pt"
    REPLAY = "replay"
    OLD_CHECKPOINT = "checkpoint.pkl"
    POLICY = "policy.pt"
    BEST_POLICY = "best_policy.pt"
    """The policy of the best unassisted evaluation so far, kept as Stable-Baselines3's
    EvalCallback keeps best_model: off-policy learners can lose a gait they found, and a
    researcher wants the one they saw walk."""
    SELECTION = "selection.json"
    CLONE = "clone.json"
    """How a run that starts from the stepping controller cloned it (`rl.learning.cloning`)."""
    SB3_POLICY = "policy.zip"
    SB3_BEST_POLICY = "best_policy.zip"
    SB3_LEARNER = "sb3-td3"
    """A run of Stable-Baselines3's TD3 (`rl.learning.sb3_baseline`) says so in config.json's
    "learner" (a key TrainConfig leaves out) and keeps SB3's policy files; so do those of the
    other algorithms there ("sb3-sac", "sb3-crossq": `sb3_learners`)."""
    TENSORBOARD = "tensorboard"
    FILES = (
        CONFIG,
        PROVENANCE,
        PROGRESS,
        SCHEDULE_LOG,
        CHECKPOINT,
        OLD_CHECKPOINT,
        POLICY,
        BEST_POLICY,
        SELECTION,
        CLONE,
        SB3_POLICY,
        SB3_BEST_POLICY,
    )

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    def __truediv__(self, name: str) -> Path:
        return self.path / name

    def holds_run(self) -> bool:
        folders = (self.TENSORBOARD, self.REPLAY)
        return any((self.path / name).exists() for name in (*self.FILES, *folders))

    @classmethod
    def refuse_runs(cls, paths: Iterable[str | Path], overwrite: bool = False) -> None:
        """RunExistsError if one of `paths` holds a run, unless `overwrite`: what `create`
        checks, so that a run can be refused before it is built and its folder made."""
        if overwrite:
            return
        for run in map(cls, paths):
            if run.holds_run():
                raise RunExistsError(
                    f"{run.path} already holds a training run; continue it with --resume, "
                    f"write elsewhere, or pass --overwrite to replace it"
                )

    @classmethod
    def create(cls, path: str | Path, overwrite: bool = False) -> RunDir:
        """The folder for a new run: made if missing; RunExistsError if it holds a run, unless
        `overwrite`, which removes that run's files first."""
        cls.refuse_runs([path], overwrite)
        run = cls(path)
        if run.holds_run():
            run.clear()
        run.path.mkdir(parents=True, exist_ok=True)
        return run

    @classmethod
    def create_all(cls, paths: Iterable[str | Path], overwrite: bool = False) -> list[RunDir]:
        """`create` of each of `paths`, all checked before any is made or cleared."""
        paths = list(paths)
        cls.refuse_runs(paths, overwrite)
        return [cls.create(path, overwrite) for path in paths]

    @staticmethod
    def seed_folder(out: str | Path, seed: int) -> Path:
        """The run folder of `seed` among runs of several seeds in `out`."""
        return Path(out) / f"seed{seed}"

    @classmethod
    def seed_runs(cls, out: str | Path) -> dict[int, RunDir]:
        """The runs of `seed_folder`s in `out`, by seed in ascending order."""
        seeds = (
            int(folder.name.removeprefix("seed"))
            for folder in Path(out).glob("seed*")
            if folder.name.removeprefix("seed").isdigit()
        )
        runs = {seed: cls(cls.seed_folder(out, seed)) for seed in sorted(seeds)}
        return {seed: run for seed, run in runs.items() if (run / cls.CONFIG).exists()}

    def clear(self) -> None:
        for name in self.FILES:
            (self.path / name).unlink(missing_ok=True)
        for folder in (self.TENSORBOARD, self.REPLAY):
            shutil.rmtree(self.path / folder, ignore_errors=True)

    @staticmethod
    def sb3_learners() -> tuple[str, ...]:
        """The "learner"s of runs of Stable-Baselines3's and sb3-contrib's algorithms, which
        keep the libraries' policy files (`rl.learning.sb3_baseline.ALGORITHMS`)."""
        from rl.learning.sb3_baseline import ALGORITHMS  # which imports this module

        return tuple(algorithm.learner for algorithm in ALGORITHMS.values())

    def learner(self) -> str | None:
        """What config.json says as "learner" (None for guidewalk's own, which says none, or
        for a folder without one)."""
        config = self.path / self.CONFIG
        return self.read_config().get("learner") if config.exists() else None

    def is_sb3(self) -> bool:
        """Whether the run is of a Stable-Baselines3 or sb3-contrib algorithm."""
        learner = self.learner()
        return learner is not None and learner in self.sb3_learners()

    def policy_path(self, best: bool = False) -> Path:
        return self._policy_path(best, self.is_sb3())

    def _policy_path(self, best: bool, sb3: bool) -> Path:
        if sb3:
            return self.path / (self.SB3_BEST_POLICY if best else self.SB3_POLICY)
        return self.path / (self.BEST_POLICY if best else self.POLICY)

    def load_policy(self, best: bool = False) -> tuple[Policy | SB3Policy, TrainConfig]:
        """The trained policy (the final one, or with `best` the best one), to act with, and
        the run's configuration; an SB3 run's policy behind the same `predict`."""
        data = self.read_config()  # read once: it also says which learner's files to load
        learner = data.get("learner")
        config, sb3 = TrainConfig.from_dict(data), learner in self.sb3_learners()
        path = self._policy_path(best, sb3)
        if best and not path.exists() and self._policy_path(False, sb3).exists():
            raise FileNotFoundError(
                f"{path} not found: no evaluation of {self.path} kept a best policy (each fell "
                "from every start); its final policy is there without --best"
            )
        if not path.exists():
            raise FileNotFoundError(f"{path} not found: is {self.path} a finished guidewalk run?")
        try:
            agent = SB3Policy(path, learner) if sb3 else Policy.load(path)
        except Exception as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise CheckpointError(f"{path} cannot be loaded ({reason})") from None
        return agent, config

    # -- config ---------------------------------------------------------------------------
    def write_config(self, config: Mapping[str, Any]) -> None:
        _atomic_write(self.path / self.CONFIG, json.dumps(config, indent=2).encode())

    def read_config(self) -> dict[str, Any]:
        path = self.path / self.CONFIG
        if not path.exists():
            raise FileNotFoundError(f"{path} not found: is {self.path} a guidewalk run?")
        return json.loads(path.read_text())

    # -- provenance -----------------------------------------------------------------------
    def record_session(self, step: int, **extra: Any) -> list[str]:
        """Append this machine's `provenance` to the run's sessions, as of `step`, with `extra`
        (plain data, e.g. the policy a fine-tuned run starts from); returns what differs from
        the session the run began with (empty for a new run)."""
        path = self.path / self.PROVENANCE
        sessions = json.loads(path.read_text()) if path.exists() else []
        now = {"step": int(step), **provenance(), **extra}
        _atomic_write(path, json.dumps([*sessions, now], indent=2).encode())
        return differences(sessions[0], now) if sessions else []

    # -- progress -------------------------------------------------------------------------
    def append_progress(self, row: Mapping[str, Any]) -> None:
        path = self.path / self.PROGRESS
        new = not path.exists()
        with path.open("a", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS, extrasaction="ignore")
            if new:
                writer.writeheader()
            writer.writerow(row)

    def read_progress(self) -> list[dict[str, str]]:
        path = self.path / self.PROGRESS
        if not path.exists():
            raise FileNotFoundError(f"{path} not found: is {self.path} a guidewalk run?")
        with path.open(newline="") as handle:
            return list(csv.DictReader(handle))

    def truncate_progress(self, step: int) -> None:
        """Drop the rows after `step` (a resume continues from its checkpoint's step)."""
        if not (self.path / self.PROGRESS).exists():
            return
        rows = [row for row in self.read_progress() if int(row["step"]) <= step]
        with (self.path / self.PROGRESS).open("w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=PROGRESS_FIELDS, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)

    def write_selection(self, candidates: Iterable[Mapping[str, Any]]) -> None:
        _atomic_write(self.path / self.SELECTION, json.dumps(list(candidates), indent=2).encode())

    def write_schedule_log(self, log: Iterable[Mapping[str, Any]]) -> None:
        _atomic_write(self.path / self.SCHEDULE_LOG, json.dumps(list(log), indent=1).encode())

    # -- checkpoint -----------------------------------------------------------------------
    def write_checkpoint(self, state: Mapping[str, Any]) -> Path:
        """`state` (tensors and plain data) with the format number, to a temporary file that
        is renamed over the checkpoint: an interrupted write leaves the previous one."""
        path = self.path / self.CHECKPOINT
        tmp = path.with_name(path.name + ".tmp")
        torch.save({"format": CHECKPOINT_FORMAT, **_plain(state)}, tmp)
        with tmp.open("rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
        return path

    def read_checkpoint(self) -> dict[str, Any]:
        """The checkpoint's state; CheckpointError, in one line, for an old, foreign or
        corrupted file."""
        path = self.path / self.CHECKPOINT
        if not path.exists():
            if self.is_sb3():
                from rl.learning.sb3_baseline import algorithm_of  # which imports this module

                raise CheckpointError(
                    f"{self.path} is a run of {algorithm_of(self.learner()).title}, which "
                    "keeps no checkpoint: it does not resume"
                )
            if (self.path / self.OLD_CHECKPOINT).exists():
                raise CheckpointError(
                    f"{self.path / self.OLD_CHECKPOINT} has checkpoint format 1 (a pickle of "
                    f"live objects), which this guidewalk no longer loads; retrain the run"
                )
            raise FileNotFoundError(f"no checkpoint at {path}")
        try:
            state = torch.load(path, weights_only=True)
        except Exception as exc:  # a truncated or foreign file can fail in many ways
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise CheckpointError(
                f"{path} is corrupted or not a guidewalk checkpoint ({reason})"
            ) from None
        if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
            found = state.get("format") if isinstance(state, dict) else type(state).__name__
            raise CheckpointError(
                f"{path} has checkpoint format {found!r}; this guidewalk reads {CHECKPOINT_FORMAT}"
            )
        return state


def _plain(value: Any) -> Any:
    """Tensors and Python data only: numpy scalars become Python numbers and arrays tensors,
    which `torch.load(weights_only=True)` reads without running pickled code."""
    if isinstance(value, Mapping):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return type(value)(_plain(item) for item in value)
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return torch.from_numpy(value.copy())
    return value


def _atomic_write(path: Path, payload: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("wb") as handle:
        handle.write(payload)
        handle.flush()
        os.fsync(handle.fileno())
    os.replace(tmp, path)
