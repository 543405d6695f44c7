"""Assistance schedules: how strongly the parent system helps as training goes on.

The assistance is a vector x >= 0, e.g. the parent system's (balance, propulsion) gains; x = 0 is
no help. A trainer applies `schedule.x`, calls `schedule.update(step, evaluate, average_return)`
after every training iteration, and stores `schedule.state_dict()` (plain JSON types) in its
checkpoints; `load_state_dict` resumes the schedule exactly where it was. `schedule.log` keeps
every change of x.

- `ConstantSchedule`: x0 throughout (x0 = 0 trains without a parent system).
- `LinearSchedule`: x0 (1 - step / decay_steps), exactly 0 from decay_steps on.
- `ExponentialSchedule`: x0 2^(-step / half_life), exactly 0 once that factor is down to `floor`.
- `LearnerCentredCurriculum`: Yu, Turk & Liu (2018), the paper's schedule (Sec. IV-A), which
  lowers x only as fast as the policy copes; its search lives in `controllers.curriculum`.

`make_schedule(name, x0, **params)` builds any of them by name, and
`make_schedule(s.name, s.x0, **s.params)` builds a twin of s, e.g. to load a checkpoint into.
"""

from __future__ import annotations

import inspect
import math
import operator
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, ClassVar, Self

import numpy as np
from numpy.typing import ArrayLike, NDArray

from controllers.curriculum import (
    CurriculumParams,
    Evaluate,
    Trial,
    evaluate_at,
    lower_assistance,
)
from toolbox.arguments import check_numbers, numeric_parameters

__all__ = [
    "SCHEDULES",
    "ConstantSchedule",
    "ExponentialSchedule",
    "LearnerCentredCurriculum",
    "LinearSchedule",
    "LogRecord",
    "Schedule",
    "make_schedule",
]


@dataclass(frozen=True)
class LogRecord:
    """One change of the assistance; for the curriculum, one search (even one that kept x)."""

    step: int
    """Environment steps so far when x changed."""
    x: tuple[float, ...]
    """The new assistance."""
    average_return: float | None = None
    """The average return that set off the curriculum's search (None for the decays)."""
    trials: tuple[Trial, ...] = ()
    """The curriculum's evaluations during the search, in the order made."""

    def to_dict(self) -> dict[str, Any]:
        """The record as plain JSON types."""
        trials = [
            {**asdict(t), "direction": list(t.direction), "x": list(t.x)} for t in self.trials
        ]
        return {**asdict(self), "x": list(self.x), "trials": trials}

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> LogRecord:
        """Inverse of `to_dict`."""
        trials = tuple(
            Trial(
                direction=tuple(t["direction"]),
                step=t["step"],
                x=tuple(t["x"]),
                mean_return=t["mean_return"],
                accepted=t["accepted"],
            )
            for t in record["trials"]
        )
        return cls(record["step"], tuple(record["x"]), record["average_return"], trials)


def _assistance_vector(x0: ArrayLike) -> NDArray[np.float64]:
    x = np.array(x0, dtype=float)
    if x.ndim != 1 or x.size == 0 or not np.all(np.isfinite(x)) or np.any(x < 0):
        raise ValueError(
            f"x0 must be a non-empty vector of finite, non-negative assistance values; got {x0!r}"
        )
    return x


class Schedule(ABC):
    """How the assistance x evolves with training; subclasses implement `_advance`.

    `x` is held between updates; `final_phase` says that x has reached 0 for good, `done` that
    the schedule has nothing left to do (only the curriculum ever finishes: after the decays,
    the trainer's own budget ends training).
    """

    name: ClassVar[str]
    """Name under which `make_schedule` knows the schedule."""

    def __init__(self, x0: ArrayLike) -> None:
        self._x0 = _assistance_vector(x0)
        self._x = self._x0.copy()
        self._step: int | None = None
        self._log: list[LogRecord] = []

    @classmethod
    def from_params(cls, x0: ArrayLike, **params: Any) -> Self:
        """The schedule from x0 and the plain-typed `params` (the inverse of `params`)."""
        return cls(x0, **params)

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        """The names `from_params` takes besides x0."""
        return tuple(inspect.signature(cls.__init__).parameters)[2:]

    @classmethod
    def numeric_params(cls) -> dict[str, bool]:
        """The parameters of `from_params` that are numbers (`toolbox.arguments`)."""
        return numeric_parameters(cls.__init__)

    @property
    @abstractmethod
    def params(self) -> dict[str, Any]:
        """The constructor's arguments besides x0, as plain types."""

    @property
    def x0(self) -> NDArray[np.float64]:
        """The initial assistance (a copy)."""
        return self._x0.copy()

    @property
    def x(self) -> NDArray[np.float64]:
        """The current assistance (a copy)."""
        return self._x.copy()

    @property
    def step(self) -> int | None:
        """Environment steps at the last update (None before the first)."""
        return self._step

    @property
    def log(self) -> list[LogRecord]:
        """Every change of x so far (and every search of the curriculum), oldest first."""
        return list(self._log)

    @property
    def final_phase(self) -> bool:
        """x is 0 and stays 0: the policy trains alone."""
        return not self._x.any()

    @property
    def done(self) -> bool:
        """Whether the schedule has finished."""
        return False

    def update(
        self,
        step: int,
        evaluate: Evaluate | None = None,
        average_return: float | None = None,
    ) -> NDArray[np.float64]:
        """Advance the schedule after a training iteration.

        Parameters
        ----------
        step
            Environment steps so far; never less than at the previous update.
        evaluate
            evaluate(x) runs rollouts of the current policy at assistance x and returns their mean
            return. Only the curriculum uses it.
        average_return
            The policy's average return over the last iteration, at the current x. Only the
            curriculum uses it, and measures it with evaluate(x) when it is None.

        Returns
        -------
        The assistance for the next iteration (a copy of `x`).
        """
        step = operator.index(step)
        if step < 0 or (self._step is not None and step < self._step):
            raise ValueError(f"step must be >= 0 and not decrease; got {step} after {self._step}")
        self._step = step
        self._advance(step, evaluate, average_return)
        return self.x

    @abstractmethod
    def _advance(self, step: int, evaluate: Evaluate | None, average_return: float | None) -> None:
        """Set x for the next iteration, through `_move`."""

    def _move(
        self,
        step: int,
        x: NDArray[np.float64],
        average_return: float | None = None,
        trials: tuple[Trial, ...] = (),
    ) -> None:
        self._x = x
        self._log.append(LogRecord(step, tuple(x.tolist()), average_return, trials))

    def state_dict(self) -> dict[str, Any]:
        """Everything needed to resume, as plain JSON types; it also names the schedule, x0 and
        params, which `load_state_dict` checks."""
        return {
            "name": self.name,
            "x0": self._x0.tolist(),
            "params": self.params,
            "x": self._x.tolist(),
            "step": self._step,
            "log": [record.to_dict() for record in self._log],
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        """Resume from `state_dict()` of a schedule built alike; ValueError if it was not."""
        mine = (self.name, self._x0.tolist(), self.params)
        theirs = (state["name"], list(state["x0"]), dict(state["params"]))
        if theirs != mine:
            raise ValueError(
                "the state belongs to schedule {!r} from x0 = {} with {}; this is {!r} from "
                "x0 = {} with {}".format(*theirs, *mine)
            )
        self._x = np.array(state["x"], dtype=float)
        self._step = state["step"]
        self._log = [LogRecord.from_dict(record) for record in state["log"]]


class ConstantSchedule(Schedule):
    """x0 throughout: a fixed parent system, or none with x0 = 0."""

    name = "constant"

    @property
    def params(self) -> dict[str, Any]:
        return {}

    def _advance(self, step: int, evaluate: Evaluate | None, average_return: float | None) -> None:
        pass


class _Decay(Schedule):
    """x0 times a factor of the step, and exactly 0 from `zero_step` on."""

    @property
    @abstractmethod
    def zero_step(self) -> int:
        """The first step at which x is 0."""

    @abstractmethod
    def _factor(self, step: int) -> float:
        """The fraction of x0 at a step before `zero_step`."""

    def _advance(self, step: int, evaluate: Evaluate | None, average_return: float | None) -> None:
        x = self._x0 * (self._factor(step) if step < self.zero_step else 0.0)
        if not np.array_equal(x, self._x):
            self._move(step, x)


class LinearSchedule(_Decay):
    """x0 (1 - step / decay_steps): straight down to exactly 0 at `decay_steps`."""

    name = "linear"

    def __init__(self, x0: ArrayLike, decay_steps: int) -> None:
        super().__init__(x0)
        if isinstance(decay_steps, bool) or not isinstance(decay_steps, int) or decay_steps < 1:
            raise ValueError(f"decay_steps must be a positive integer; got {decay_steps!r}")
        self.decay_steps = decay_steps
        """Environment steps over which x falls from x0 to 0."""

    @property
    def params(self) -> dict[str, Any]:
        return {"decay_steps": self.decay_steps}

    @property
    def zero_step(self) -> int:
        return self.decay_steps

    def _factor(self, step: int) -> float:
        return 1.0 - step / self.decay_steps


class ExponentialSchedule(_Decay):
    """x0 2^(-step / half_life), and exactly 0 from the first step at which that factor is at or
    below `floor`: zero_step = ceil(half_life log2(1 / floor)). A pure exponential never ends."""

    name = "exponential"

    def __init__(self, x0: ArrayLike, half_life: float, floor: float = 0.01) -> None:
        super().__init__(x0)
        if not (math.isfinite(half_life) and half_life > 0):
            raise ValueError(f"half_life must be a positive number of steps; got {half_life!r}")
        if not 0 < floor < 1:
            raise ValueError(f"floor must lie in (0, 1); got {floor!r}")
        self.half_life = float(half_life)
        """Environment steps in which x halves."""
        self.floor = float(floor)
        """Fraction of x0 at which x snaps to 0."""

    @property
    def params(self) -> dict[str, Any]:
        return {"half_life": self.half_life, "floor": self.floor}

    @property
    def zero_step(self) -> int:
        return math.ceil(self.half_life * math.log2(1.0 / self.floor))

    def _factor(self, step: int) -> float:
        return 0.5 ** (step / self.half_life)


class LearnerCentredCurriculum(Schedule):
    """Yu, Turk & Liu's learner-centred curriculum (2018), the paper's schedule (Sec. IV-A).

    Training runs in stages at a fixed x. After each iteration, once the average return reaches
    advance_threshold R_ref, or the stage has lasted max_stage_iterations (Yu's code searches
    then too), `lower_assistance` moves x and a new stage begins. At x = 0 the final phase trains
    without help until the average return reaches final_threshold R_ref, or for at most
    max_stage_iterations; then the curriculum is `done`.

    Parameters
    ----------
    x0
        Assistance strong enough that the policy succeeds with it; not 0.
    params
        Thresholds and limits; Yu's by default.
    reference_return
        R_ref, the mean return of the policy trained at x0. If None, the first update measures it
        as the mean of `reference_evaluations` calls of evaluate(x0), so the policy should have
        been trained at x0 by then.

    `update` needs `evaluate`; it takes the average return from `average_return` when given
    (Yu: the mean over the training rollouts), else from evaluate(x).
    """

    name = "curriculum"

    def __init__(
        self,
        x0: ArrayLike,
        params: CurriculumParams | None = None,
        reference_return: float | None = None,
    ) -> None:
        super().__init__(x0)
        if not self._x0.any():
            raise ValueError("the curriculum needs assistance to withdraw; x0 is 0")
        if reference_return is not None:
            reference_return = _check_reference(reference_return, "reference_return")
        self._params = CurriculumParams() if params is None else params
        self._given_reference = reference_return
        self._reference_return = reference_return
        self._stage_iterations = 0
        self._done = False
        self._reached_reference = False

    @classmethod
    def from_params(
        cls, x0: ArrayLike, reference_return: float | None = None, **params: Any
    ) -> Self:
        return cls(x0, CurriculumParams(**params), reference_return)

    @classmethod
    def param_names(cls) -> tuple[str, ...]:
        return (*(f.name for f in fields(CurriculumParams)), "reference_return")

    @classmethod
    def numeric_params(cls) -> dict[str, bool]:
        return {**numeric_parameters(CurriculumParams), **numeric_parameters(cls.__init__)}

    @property
    def params(self) -> dict[str, Any]:
        return {**asdict(self._params), "reference_return": self._given_reference}

    @property
    def reference_return(self) -> float | None:
        """R_ref, given or measured (None until the first update measures it)."""
        return self._reference_return

    @property
    def stage_iterations(self) -> int:
        """Training iterations since x last changed or the final phase began."""
        return self._stage_iterations

    @property
    def done(self) -> bool:
        return self._done

    @property
    def reached_reference(self) -> bool:
        """Whether the final phase ended with the average return at final_threshold R_ref (False
        while it runs, or when it ended at the iteration cap)."""
        return self._reached_reference

    def _advance(self, step: int, evaluate: Evaluate | None, average_return: float | None) -> None:
        if self._done:
            return
        if evaluate is None:
            raise ValueError("the curriculum needs evaluate(x) to measure and search")
        p = self._params
        if self._reference_return is None:
            samples = [evaluate_at(evaluate, self._x0) for _ in range(p.reference_evaluations)]
            measured = float(np.mean(samples))
            if not measured > 0:  # the policy does not succeed with help yet: keep training at x0
                return
            self._reference_return = measured
        reference = self._reference_return
        self._stage_iterations += 1
        capped = self._stage_iterations >= p.max_stage_iterations
        value = evaluate_at(evaluate, self._x) if average_return is None else float(average_return)
        if not math.isfinite(value):
            raise ValueError(f"average_return must be finite; got {average_return!r}")
        if self.final_phase:
            self._reached_reference = value >= p.final_threshold * reference
            self._done = self._reached_reference or capped
        elif capped or value >= p.advance_threshold * reference:
            scale = float(np.linalg.norm(self._x0))
            x, trials = lower_assistance(self._x, evaluate, reference, p, scale)
            self._stage_iterations = 0
            self._move(step, x, value, tuple(trials))

    def state_dict(self) -> dict[str, Any]:
        return {
            **super().state_dict(),
            "reference_return": self._reference_return,
            "stage_iterations": self._stage_iterations,
            "done": self._done,
            "reached_reference": self._reached_reference,
        }

    def load_state_dict(self, state: Mapping[str, Any]) -> None:
        super().load_state_dict(state)
        self._reference_return = state["reference_return"]
        self._stage_iterations = state["stage_iterations"]
        self._done = state["done"]
        self._reached_reference = state["reached_reference"]


def _check_reference(value: float, what: str) -> float:
    if not (math.isfinite(value) and value > 0):
        raise ValueError(
            f"{what} must be a positive return (thresholds are fractions of it); got {value!r}"
        )
    return float(value)


SCHEDULES: dict[str, type[Schedule]] = {
    cls.name: cls
    for cls in (ConstantSchedule, LinearSchedule, ExponentialSchedule, LearnerCentredCurriculum)
}
"""Every schedule by name."""


def make_schedule(name: str, x0: ArrayLike, **params: Any) -> Schedule:
    """The schedule called `name`, from x0 and its own parameters (see each class).

    >>> make_schedule("linear", [2000.0, 1000.0], decay_steps=100_000).update(50_000)
    array([1000.,  500.])
    """
    try:
        cls = SCHEDULES[name]
    except KeyError:
        raise ValueError(
            f"unknown schedule {name!r}; choose one of {', '.join(SCHEDULES)}"
        ) from None
    unknown = sorted(set(params) - set(cls.param_names()))
    if unknown:
        raise ValueError(
            f"schedule {name!r} has no parameter {', '.join(unknown)}; it takes "
            f"{', '.join(cls.param_names()) or 'none'}"
        )
    check_numbers(params, cls.numeric_params(), f"schedule {name!r}")  # text for a number
    return cls.from_params(x0, **params)
