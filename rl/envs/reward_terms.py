"""Reward terms of the walking environments, chosen by name and weight.

Every term is signed so that a positive weight asks for more of what it names: penalties are
negative. With weights w and raw terms r the step reward is sum_k w_k r_k.

| name       | raw value per control step                                                       |
| ---------- | -------------------------------------------------------------------------------- |
| `or`       | r_or of the toolbox's orthant automaton (+1 or -1) on (theta1, theta2, dtheta1,   |
|            | dtheta2) after the leg swap; the variant is the environment's `automaton`        |
| `for`      | r_for = 2 H(x_hip(t) - x_hip(t-1)) - 1 (+1 when the hip moved forward, else -1)   |
| `alive`    | +1 on every step that does not end in a fall                                     |
| `fall`     | -1 on the step that ends in a fall, else 0                                       |
| `jerk`     | -abs(a_t - a_(t-1))^2 of the normalised action (0 on the first step)             |
| `energy`   | -sum abs(normalised torque), each torque divided by its limit                    |
| `distance` | at the episode's last step (fall or time limit): the stance foot's forward       |
|            | travel (m) since the start; 0 on every other step                                |
| `progress` | the stance foot's forward travel (m) in this step, the jump to the new stance    |
|            | foot at a touchdown included: over an episode these add up to `distance`          |
| `speed`    | 1 - abs(v - v*) / v* of the hip's forward speed v over the step, floored at -1:  |
|            | 1 at the target speed v*, 0 standing or at 2 v*, -1 walking back at v*          |
| `step`     | at a touchdown, (min(max(p, 0), s*) / s*)^2 against the target step length s*,   |
|            | where p = min(s, s_prev) pays the step s no more than the step before it, and s  |
|            | is the smaller of the landing foot's jump ahead of the other foot and half its   |
|            | stride (its travel since it last landed); 0 otherwise                            |
| `symmetry` | at a touchdown, -min(abs(j - j_prev) / s*, 1) of the landing foot's jump j ahead |
|            | of the other foot against the jump of the step before it (0 on the first         |
|            | touchdown): 0 in a walk of equal steps, -1 from a difference of s* (a limp)      |
| `swing`    | at a touchdown, min(t, 2 t*) / t* - 1 of the time t the landing foot swung (was  |
|            | off the ground while the other foot was on it) against the target t*: -1 for a   |
|            | foot that never left it or hopped, 0 at t*, at most +1; 0 on every other step    |
| `single`   | +1 on a step that ends with exactly one foot on the ground, else 0 (always 0 on  |
|            | the compass, whose pinned feet have no contacts)                                 |
| `flight`   | -1 on a step that ends with neither foot on the ground, else 0 (always 0 on the  |
|            | pinned compass)                                                                  |
| `width`    | -max(0, d - d*) / d* of the lateral distance d between the two feet (m) against  |
|            | the widest base of support d*: 0 within it, -1 at 2 d* (constant in the plane,   |
|            | where the feet keep the hips' lateral offset)                                    |
| `heading`  | -abs(psi) of the pelvis's heading psi (rad, 0 facing +x; `BodyState.heading`):   |
|            | 0 walking straight ahead, and always 0 in the plane                              |

The measurements quoted below, as infant_planar.md or infant_3d.md, are the lab logs in
docs/experiments/.

`HARNACK_WEIGHTS` are Harnack et al.'s (orthant 0.01, jerk 0.001, fall 10, final distance 1),
the compass environment's default.

`speed` and `step` shape *how* the robot walks. At a fixed speed v the cadence is v / s, so
paying each step (s / s*)^2 pays v s / s*^2 per second: more for longer steps up to s*, less
beyond (fewer steps, each capped at 1), so the cadence comes out as v* / s*, and a shuffle of
short steps earns little however fast it steps. No step is penalised: with a penalty for short
and backward steps (min(s, s*) / s* - 1/2, floored at -1) the infant learnt to stand, since its
first clumsy steps cost; paying only steps beyond s* / 2 left no gradient below that, and it
shuffled in 4 cm steps (infant_planar.md, "The infant's gait"). `speed` rises
linearly from standing, so that a learner that stands still is drawn towards walking (a Gaussian
kernel about v* is nearly flat there, and policies trained with one stood: infant_planar.md), and
falls again past v*, against scurrying. Their targets are the environment's `target_speed` and
`target_step`.

The step is the smaller of the jump and half the stride, because each alone pays a limp. The
jump pays a gallop: with one foot landing 18 cm ahead of the other and the other landing 15 cm
behind it, every second step is paid in full for 3 cm of progress a cycle (measured: the
infant's policies galloped, with a step-length symmetry index of 10-20). Half the stride pays a
step-to gait, one foot stepping 18 cm ahead and the other only up to it, as a walk of 9-cm
steps (measured: step-length symmetry indices of 0.7-3.9 on 2 of 5 seeds). In a symmetric walk
the two are equal.

Each step is paid no more than the step before it, so that the short step of a limp is paid
twice. Half the stride already pays a limp's long step only the mean of the two, but that left all 5
infant seeds outside the band's step-length symmetry (indices 0.26-0.46, infant_planar.md): a limp
of 17- and 12-cm steps earned 14.5^2 + 12^2 where a walk of 14.5-cm steps earns 2 * 14.5^2. Paid
min(s_k, s_(k-1)), the limp earns 2 * 12^2: the short step sets the pay of both.

`symmetry` charges the limp that pay leaves. Paid min(s_k, s_(k-1)), 4 of 5 infant seeds still
limped out of the band (length symmetry indices 0.17-0.42 over 20 starts, infant_planar.md):
the min caps a step's pay but charges nothing, and a limp whose steps both pass s* (one seed's
33 and 20 cm) is paid in full. Consecutive touchdowns are the two legs' steps in turn, so the
difference of their jumps is the symmetry index's numerator, step by step; a standing learner,
which has no touchdowns, is not charged at all. Measured over 5 infant seeds: at 1.0 the median
index went from 0.27 to 0.11 and 2 seeds walked in the band (1 without); at 2.0 3 of 5 hopped,
since two feet landing together make equal jumps.

`swing` is what stops a patter. Paid by the step, a shuffle of 2 cm steps at 16 a second earns
little of `step`, yet `speed` pays its 0.3 m/s every control step (measured: 0 of 5 infant seeds in
the band, infant_planar.md); a touchdown after a swing shorter than t* costs, in proportion, and one
after a swing of up to 2 t* earns, as the feet-air-time term of Rudin et al. 2021 (legged_gym). A
swing is the time the foot was off the ground while the other foot was on it: the time off the
ground alone counted a two-footed hop's flight as a swing of the landing foot, so a hop with long
flights earned what a walk's swings earn (infant_planar.md, "Hops": 16 of 18 infant policies
hopped). Counted this way, a hop's landings have swung 0 and cost as much as a shuffle's.

`single` is the dense counterpart of `swing`. `swing` pays at the touchdown only, and a learner
that has found a shuffle does not leave it: 2 of 5 infant seeds with the mirror loss pattered at
5-8 steps/s with both feet down 72-76 % of the time, and stayed there for 350k steps, though
their shuffle earned -2 per second against a walk's +2 (speed 1.5, step 0.25, swing -3.1 against
0.6, 1.2 and 0.4: infant_planar.md). Paid on every control step in single support, lifting a foot
pays at once. Neither foot down (a hop or a run) earns nothing, as both down does. Measured at 0.02
over 5 seeds it lengthened the median step (0.27 -> 0.35 leg lengths) and cost success
(95 % -> 80 %), so the infant's profile leaves it out.

`flight` is against the bounce. A walk always has a foot on the ground; without the mirror
loss none of 10 infant seeds hopped, but their gaits spent 13-16 % of the time with both feet off it
(infant_planar.md, "Against the hop"), outside the toddler band's 10 %. `single` pays one foot down
against two and leaves a flight unpaid, so it does not tell a bounce from a walk.

`width` is against the straddle. Every 3D infant policy that learnt to stand did so on feet
0.42-0.46 m apart (the median step width of 20 starts, infant_3d.md), three times
a toddler's widest base of support: a split stance is stable, and nothing in the other terms
costs it. Paid densely, as the posture it is, beyond the band's 0.15 m (`target_width`), and
not floored: capped at -1 (from 0.30 m), it left a 0.37-m straddle no gradient (one scout,
infant_3d.md), and the legs bound the width anyway.

`heading` is against the turn. MIMo's policies and the 3D infant's turned 0.5-1.5 rad in 10 s
while they scurried (infant_3d.md), and a turn costs the forward terms only its cosine: 0.5 rad
loses 12 % of the progress. Paid densely on the heading itself, not its rate, so that a policy
which has turned is drawn back, as the parent's yaw axis draws it while it helps.

`progress` pays the final distance as it accrues. Both give an episode the same undiscounted
return, but a learner discounting by gamma = 0.99 sees a terminal reward only in the last few
hundred steps, and cannot predict it at all: how far the foot has come since the start is not
in the observation.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from toolbox.rewards import OrthantReward, forward_reward

__all__ = ["HARNACK_WEIGHTS", "TERMS", "RewardTerms", "check_weights"]

TERMS: tuple[str, ...] = (
    "or",
    "for",
    "alive",
    "fall",
    "jerk",
    "energy",
    "distance",
    "progress",
    "speed",
    "step",
    "symmetry",
    "swing",
    "single",
    "flight",
    "width",
    "heading",
)
HARNACK_WEIGHTS: dict[str, float] = {"or": 0.01, "jerk": 0.001, "fall": 10.0, "distance": 1.0}


def check_weights(rewards: Mapping[str, float] | None) -> dict[str, float]:
    """The weights as a dict of floats; ValueError naming any unknown term or non-finite
    weight."""
    weights = dict(HARNACK_WEIGHTS if rewards is None else rewards)
    unknown = sorted(set(weights) - set(TERMS))
    if unknown:
        raise ValueError(
            f"unknown reward term(s) {', '.join(unknown)}; choose from {', '.join(TERMS)}"
        )
    for name, weight in weights.items():
        try:
            value = float(weight)
        except (TypeError, ValueError):
            raise ValueError(f"reward weight {name!r} must be a number, got {weight!r}") from None
        if value != value or value in (float("inf"), float("-inf")):
            raise ValueError(f"reward weight {name!r} must be finite, got {weight}")
        weights[name] = value
    return weights


class RewardTerms:
    """All terms of one environment, step by step: `__call__` returns the step's reward and
    writes `reward_<name>` (the weighted contribution) of every term into the step's info."""

    __slots__ = (
        "_landings",
        "_orthant",
        "_prev_action",
        "_prev_hip_x",
        "_prev_jump",
        "_prev_step",
        "_prev_travel",
        "_w",
        "dt",
        "keys",
        "target_speed",
        "target_step",
        "target_swing",
        "target_width",
        "weights",
    )

    def __init__(
        self,
        weights: Mapping[str, float] | None,
        automaton: str = "harnack",
        *,
        dt: float = 0.01,
        target_speed: float = 0.5,
        target_step: float = 0.2,
        target_swing: float = 0.2,
        target_width: float = 0.15,
    ) -> None:
        for label, value in (
            ("dt", dt),
            ("target_speed", target_speed),
            ("target_step", target_step),
            ("target_swing", target_swing),
            ("target_width", target_width),
        ):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{label} must be positive and finite, got {value}")
        self.dt = float(dt)
        self.target_speed = float(target_speed)
        self.target_step = float(target_step)
        self.target_swing = float(target_swing)
        self.target_width = float(target_width)
        self.weights = check_weights(weights)
        self._orthant = OrthantReward(automaton)
        self.keys = tuple(f"reward_{name}" for name in TERMS)
        self._w = tuple(self.weights.get(name, 0.0) for name in TERMS)
        self._prev_action: list[float] | None = None
        self._prev_hip_x = 0.0
        self._prev_travel = 0.0
        self._prev_step: float | None = None
        self._prev_jump: float | None = None
        self._landings: list[float | None] = [None, None]

    @property
    def automaton(self) -> str:
        return self._orthant.automaton.name

    @property
    def adherence(self) -> float:
        """The episode's cycle adherence so far (`toolbox.rewards.cycle_adherence` of its
        states), counted by the orthant term whatever its weight."""
        return self._orthant.adherence

    def state_dict(self) -> dict[str, Any]:
        return {
            "prev_action": self._prev_action,
            "prev_hip_x": self._prev_hip_x,
            "prev_travel": self._prev_travel,
            "prev_step": self._prev_step,
            "prev_jump": self._prev_jump,
            "landings": list(self._landings),
            "orthant": self._orthant.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        prev = state["prev_action"]
        self._prev_action = None if prev is None else list(prev)
        self._prev_hip_x, self._prev_travel = state["prev_hip_x"], state["prev_travel"]
        self._prev_step, self._prev_jump = state["prev_step"], state["prev_jump"]
        self._landings = list(state["landings"])
        self._orthant.load_state_dict(state["orthant"])

    @property
    def last_jump(self) -> float:
        """The last touchdown's jump, the landing foot's advance over the other (m; 0 before
        the first), which `step` and `symmetry` compare the next touchdown with."""
        return 0.0 if self._prev_jump is None else self._prev_jump

    def reset(self, state: tuple[float, float, float, float], hip_x: float) -> None:
        self._orthant.reset(state)
        self._prev_action = None
        self._prev_hip_x = hip_x
        self._prev_travel = 0.0
        self._prev_step = None
        self._prev_jump = None
        self._landings = [None, None]

    def __call__(
        self,
        state: tuple[float, float, float, float],
        hip_x: float,
        action: list[float],
        effort: float,
        fell: bool,
        travel: float,
        ended: bool,
        info: dict[str, Any],
    ) -> float:
        """One step: `action` the clipped normalised action, `effort` the sum of absolute
        normalised torques, `travel` the stance foot's forward travel since the start, `ended`
        whether this is the episode's last step; the terms go into `info` (one dict per step,
        not a second one to merge; `info["touchdown"]`, `info["stance"]` (the landing leg) and
        `info["swing_time"]` are read for the step and swing terms, `info["single_support"]`
        for the single term, `info["flight"]` for the flight term, `info["foot_width"]` for
        the width term and `info["heading"]` for the heading term)."""
        prev = self._prev_action
        jerk = 0.0
        if prev is not None:
            for a, b in zip(action, prev, strict=True):
                jerk += (a - b) * (a - b)
        (
            w_or,
            w_for,
            w_alive,
            w_fall,
            w_jerk,
            w_energy,
            w_distance,
            w_progress,
            w_speed,
            w_step,
            w_symmetry,
            w_swing,
            w_single,
            w_flight,
            w_width,
            w_heading,
        ) = self._w
        r_or = w_or * self._orthant(state)
        r_for = w_for * forward_reward(hip_x, self._prev_hip_x)
        r_alive = 0.0 if fell else w_alive
        r_fall = -w_fall if fell else 0.0
        r_jerk = -w_jerk * jerk
        r_energy = -w_energy * effort
        r_distance = w_distance * travel if ended else 0.0
        advance = travel - self._prev_travel
        r_progress = w_progress * advance
        r_speed = 0.0
        if w_speed:
            v, target = (hip_x - self._prev_hip_x) / self.dt, self.target_speed
            r_speed = w_speed * max(-1.0, 1.0 - abs(v - target) / target)
        r_step = r_symmetry = 0.0
        if info["touchdown"]:
            leg = info["stance"]  # the landing foot, now in stance
            last, self._landings[leg] = self._landings[leg], travel
            step = advance if last is None else min(advance, 0.5 * (travel - last))
            paid = step if self._prev_step is None else min(step, self._prev_step)
            self._prev_step = step
            s_target = self.target_step
            ratio = min(max(paid, 0.0), s_target) / s_target
            r_step = w_step * ratio * ratio
            if w_symmetry and self._prev_jump is not None:
                r_symmetry = -w_symmetry * min(abs(advance - self._prev_jump) / s_target, 1.0)
            self._prev_jump = advance
        r_swing = 0.0
        if w_swing and info["touchdown"]:
            t_target = self.target_swing
            r_swing = w_swing * (min(info["swing_time"], 2.0 * t_target) / t_target - 1.0)
        r_single = w_single if w_single and info["single_support"] else 0.0
        r_flight = -w_flight if w_flight and info["flight"] else 0.0
        r_width = 0.0
        if w_width:
            d_target = self.target_width
            r_width = -w_width * max(0.0, info["foot_width"] - d_target) / d_target
        r_heading = -w_heading * abs(info["heading"]) if w_heading else 0.0
        self._prev_action = action
        self._prev_hip_x = hip_x
        self._prev_travel = travel
        info["reward_or"] = r_or
        info["reward_for"] = r_for
        info["reward_alive"] = r_alive
        info["reward_fall"] = r_fall
        info["reward_jerk"] = r_jerk
        info["reward_energy"] = r_energy
        info["reward_distance"] = r_distance
        info["reward_progress"] = r_progress
        info["reward_speed"] = r_speed
        info["reward_step"] = r_step
        info["reward_symmetry"] = r_symmetry
        info["reward_swing"] = r_swing
        info["reward_single"] = r_single
        info["reward_flight"] = r_flight
        info["reward_width"] = r_width
        info["reward_heading"] = r_heading
        return (
            r_or
            + r_for
            + r_alive
            + r_fall
            + r_jerk
            + r_energy
            + r_distance
            + r_progress
            + r_speed
            + r_step
            + r_symmetry
            + r_swing
            + r_single
            + r_flight
            + r_width
            + r_heading
        )
