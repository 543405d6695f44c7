"""Rewards shaped by the walking automaton, the forward-progress baseline, and gait metrics.

r_or is the paper's eq. (12): +1 for a transition along E or for entering Q from outside, -1
otherwise. It sees states after the heel-strike leg swap, so the step O4 -> O1 is rewarded through
the reset edge. `orthant_reward` spells (12) out case by case for reading and testing; the
environment-facing forms (`OrthantReward`, `orthant_rewards`) index the automaton's precomputed
16 x 16 table instead.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from toolbox.automaton import (
    DEFAULT_AUTOMATON,
    Automaton,
    get_automaton,
    orthant_code,
    orthant_codes,
)

__all__ = [
    "OrthantReward",
    "cycle_adherence",
    "forward_reward",
    "orthant_reward",
    "orthant_rewards",
    "reward_table",
]


def orthant_reward(
    x_t: ArrayLike, x_prev: ArrayLike, automaton: Automaton | str = DEFAULT_AUTOMATON
) -> float:
    """r_or(x_t, x_prev) of eq. (12), written as its three cases."""
    automaton = get_automaton(automaton)
    prev = automaton.names_by_code[orthant_code(x_prev)]
    cur = automaton.names_by_code[orthant_code(x_t)]
    prev_in_q, cur_in_q = prev in automaton.Q, cur in automaton.Q
    if prev_in_q and cur_in_q and (prev, cur) in automaton.E:
        return 1.0
    if not prev_in_q and cur_in_q:
        return 1.0
    return -1.0


def reward_table(automaton: Automaton | str = DEFAULT_AUTOMATON) -> NDArray[np.float64]:
    """r_or for every pair of orthant codes, as a 16 x 16 array indexed [previous, current]."""
    return np.where(get_automaton(automaton).transition_table, 1.0, -1.0)


def orthant_rewards(
    x_t: ArrayLike, x_prev: ArrayLike, automaton: Automaton | str = DEFAULT_AUTOMATON
) -> NDArray[np.float64]:
    """r_or for N pairs of states at once (N x 4 each), e.g. a vector env or a whole rollout."""
    prev, cur = orthant_codes(x_prev), orthant_codes(x_t)
    if prev.shape != cur.shape:
        raise ValueError(f"x_t and x_prev hold {cur.size} and {prev.size} states")
    return np.where(get_automaton(automaton).transition_table[prev, cur], 1.0, -1.0)


class OrthantReward:
    """r_or for one environment, step by step: remembers the previous orthant, so each step costs
    four comparisons and one look-up in a flat table of Python floats.

    Call `reset(x0)` at the start of each episode, then `reward = r(x)` after every env step with
    the post-swap state. It counts the transitions since the reset and those that followed the
    automaton, so that an environment has the episode's `cycle_adherence` without keeping its
    states.
    """

    __slots__ = ("_prev", "_table", "automaton", "followed", "transitions")

    def __init__(self, automaton: Automaton | str = DEFAULT_AUTOMATON) -> None:
        self.automaton = get_automaton(automaton)
        self._table: tuple[float, ...] = tuple(reward_table(self.automaton).ravel().tolist())
        self._prev: int | None = None
        self.followed = 0
        self.transitions = 0

    def state_dict(self) -> dict[str, int | None]:
        prev = None if self._prev is None else int(self._prev)
        return {"prev": prev, "followed": self.followed, "transitions": self.transitions}

    def load_state_dict(self, state: dict[str, int | None]) -> None:
        self._prev = state["prev"]
        self.followed, self.transitions = state["followed"], state["transitions"]

    def reset(self, x0: ArrayLike) -> None:
        """Start an episode at state x0 (no reward for it: there is no previous state)."""
        self._prev = orthant_code(x0)
        self.followed = self.transitions = 0

    def __call__(self, x: ArrayLike) -> float:
        if self._prev is None:
            raise RuntimeError("OrthantReward: call reset(x0) before the first step")
        code = orthant_code(x)
        reward = self._table[16 * self._prev + code]
        self._prev = code
        self.transitions += 1
        if reward > 0.0:
            self.followed += 1
        return reward

    @property
    def adherence(self) -> float:
        """`cycle_adherence` of the states since the reset (0 before the first transition)."""
        return self.followed / self.transitions if self.transitions else 0.0


def forward_reward(x_hip_t: float, x_hip_prev: float) -> float:
    """r_for = 2 H(x_hip(t) - x_hip(t-1)) - 1 with H(0) = 0.

    H(0) = 0 makes a hip that did not move earn -1, so standing still (or a stalled simulation)
    is never rewarded as progress; a NaN displacement also earns -1.
    """
    return 1.0 if x_hip_t - x_hip_prev > 0.0 else -1.0


def cycle_adherence(states: ArrayLike, automaton: Automaton | str = DEFAULT_AUTOMATON) -> float:
    """Fraction of the N - 1 consecutive transitions of an N x 4 trajectory that follow the
    automaton (an edge of E, or entering Q from outside): the share of steps where r_or = +1.

    Every control step counts, so under a variant without self-loops ("paper") dwelling in an
    orthant counts against adherence.
    """
    codes = orthant_codes(states)
    if codes.size < 2:
        raise ValueError(f"cycle adherence needs at least 2 states, got {codes.size}")
    table = get_automaton(automaton).transition_table
    return float(table[codes[:-1], codes[1:]].mean())
