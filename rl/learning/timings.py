"""Where a training run's time goes: seconds summed per part of the trainer's work.

The trainer (`rl.learning.trainer`) times each part with `Timings.part`, always: a part costs
two `time.perf_counter` reads and a few attribute updates, about a microsecond beside steps of
a millisecond or more. `guidewalk bench trainer` (`rl.faces.bench_trainer`) reads them. A part
inside another (the curriculum's trials inside an iteration's end) counts for itself alone:
each second goes to the innermost part that holds it.

| part         | what                                                                       |
| ------------ | -------------------------------------------------------------------------- |
| `update`     | the learner's side of a step: acting, storing the transition (and its      |
|              | mirror image), the gradient steps                                          |
| `env`        | `env.step` (the parent's forces and the reward inside it), the stepping    |
|              | guide's controller (`rl.learning.guide`) and the resets                    |
| `evaluation` | the unassisted evaluation after each iteration (in a process of its own: |
|              | the wait for its result) and the curriculum's trials                       |
| `iteration`  | the rest of an iteration's end: schedule, progress row, TensorBoard, the   |
|              | best policy's file, the candidates' copies                                 |
| `checkpoint` | writing checkpoints                                                        |
| `selection`  | the final selection of the best policy among the candidates                |

What none of them holds (the loop itself, the final policy's file) is a run's wall time less
their sum.
"""

from __future__ import annotations

import time
from types import TracebackType

__all__ = ["PARTS", "Timings"]

PARTS = ("update", "env", "evaluation", "iteration", "checkpoint", "selection")


class Timings:
    """Seconds and calls per part (`PARTS`), exclusive of the parts timed inside it."""

    def __init__(self) -> None:
        self.seconds = dict.fromkeys(PARTS, 0.0)
        self.calls = dict.fromkeys(PARTS, 0)
        self._open: list[str] = []
        """The parts being timed, innermost last."""
        self._since = 0.0
        """When the innermost open part last began or resumed."""
        self._parts = {name: _Part(self, name) for name in PARTS}

    def part(self, name: str) -> _Part:
        """A context that adds the time spent in it to `name` (KeyError for another name)."""
        return self._parts[name]

    def _enter(self, name: str) -> None:
        now = time.perf_counter()
        if self._open:
            self.seconds[self._open[-1]] += now - self._since
        self._open.append(name)
        self._since = now

    def _exit(self) -> None:
        now = time.perf_counter()
        name = self._open.pop()
        self.seconds[name] += now - self._since
        self.calls[name] += 1
        self._since = now


class _Part:
    """`Timings.part`'s context: a class rather than a generator, as it wraps every step."""

    def __init__(self, timings: Timings, name: str) -> None:
        self.timings, self.name = timings, name

    def __enter__(self) -> None:
        self.timings._enter(self.name)

    def __exit__(
        self,
        kind: type[BaseException] | None,
        error: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.timings._exit()
