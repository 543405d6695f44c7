"""One learning profile per robot: everything the environments, the trainer, the experiment, the
evaluation and the benchmarks need to know about a robot, in one frozen dataclass.

Adding a robot to the learning commands means writing its `RobotProfile` here; a robot of the
registry (`guidewalk robots`) without one can be analysed but not trained (`profile` refuses it
in one line). The environments are registered with gymnasium from `PROFILES` (`rl.envs`).

The profiles are the bottom of the rl package: plain data, importing nothing of rl, so that every
wing (simulation, learning, faces) may read them.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType
from typing import Any

from robots.registry import ROBOTS
from toolbox.compass import HARNACK_PASSIVE_PERIOD, HARNACK_PASSIVE_STEP
from toolbox.errors import GuidewalkError

__all__ = ["PROFILES", "GaitBand", "Legs", "NoProfileError", "RobotProfile", "profile"]


class NoProfileError(GuidewalkError):
    """A robot of the registry that has no learning profile, or an unknown robot."""


@dataclass(frozen=True)
class Legs:
    """Where a jointed robot's legs are, for the gait phase: per leg (left first, as the
    registry's foot sites), the body whose origin is the hip point, and the bodies whose geoms
    are the foot (or, as "geom:NAME", single geoms)."""

    hip_bodies: tuple[str, str]
    feet: tuple[tuple[str, ...], tuple[str, ...]]


@dataclass(frozen=True)
class GaitBand:
    """The gait a robot should walk with, as ranges that `guidewalk evaluate` checks the median
    episode against; None leaves a criterion out. Lengths are in leg lengths."""

    leg_length: float
    """Hip-to-sole length (m) the step length is divided by."""
    speed: tuple[float, float] | None = None
    """Forward speed (m/s)."""
    cadence: tuple[float, float] | None = None
    """Steps per second."""
    step_length: tuple[float, float] | None = None
    """Step length over leg length."""
    step_period: tuple[float, float] | None = None
    """Step period (s)."""
    max_symmetry: float | None = None
    """Largest step-length and step-time symmetry index (and, with `step_width`, lateral)."""
    step_width: tuple[float, float] | None = None
    """Lateral distance between consecutive landings (m), in 3D."""
    phase: tuple[float, float] | None = None
    """When the right foot lands in the left foot's stride, as a share of it
    (`toolbox.gait_metrics.interlimb_phase`): about 0.5 in a walk, 0 in a two-footed hop."""
    max_flight: float | None = None
    """Largest share of time with neither foot on the ground: a walk has none."""
    max_heading_drift: float | None = None
    """Largest change of the pelvis's heading over an episode (rad), in 3D."""
    min_upright: float | None = None
    """Smallest share of time with the torso upright (`rl.learning.evaluation.UPRIGHT_TILT`)."""
    min_success: float = 0.9
    """Share of starts that walk the whole episode without a fall and cover `min_distance`."""
    min_distance: float = 1.0
    """Distance (m) an episode must cover to count as a success."""
    sources: str = ""
    """Where the numbers come from."""

    def __post_init__(self) -> None:
        if not self.leg_length > 0.0:
            raise ValueError(f"a gait band needs the robot's leg length (m), got {self.leg_length}")
        if not 0.0 <= self.min_success <= 1.0:
            raise ValueError(f"min_success must lie in [0, 1], got {self.min_success}")


def _frozen(mapping: Mapping[str, Any] | None = None) -> Mapping[str, Any]:
    return MappingProxyType(dict(mapping or {}))


@dataclass(frozen=True)
class RobotProfile:
    """A robot's learning settings (see the module docstring); the measurements behind each
    choice are in the comments of `PROFILES`."""

    robot: str
    """Its name in the robot registry."""
    env_id: str
    """Gymnasium id of its walking environment."""
    entry_point: str
    """"module:Class" of that environment."""
    legs: Legs | None = None
    """The jointed robots' legs (the compass's environment knows its own)."""
    distance_reward: str = "final"
    """How the reward presets pay the distance walked: "final", all of it at the episode's last
    step (Harnack et al.), "progress", each step's share as it accrues, or "none"."""
    gait_rewards: Mapping[str, float] = field(default_factory=_frozen)
    """Reward terms (`rl.envs.reward_terms`) added to every preset of this robot."""
    target_speed: float = 0.5
    """Walking speed (m/s) the parent leads towards."""
    balance: tuple[float, bool] | None = None
    """(target height (m), support only) of the parent's balance; None: its standing height,
    held two-sided."""
    schedule: str = "curriculum"
    """How the help is withdrawn (`TrainConfig.schedule`)."""
    x0: tuple[float, float] = (1.0, 1.0)
    """Initial help (balance, propulsion), as multiples of the tuned gains."""
    withdraw: float = 0.8
    """Share of the steps by which the linear schedule withdraws the help (the exponential one
    to 1 %)."""
    deadband: Mapping[str, float] = field(default_factory=_frozen)
    """Per balance axis, the error the parent leaves alone (`ParentSystem`'s deadband): help
    that catches falls rather than holds a pose; empty: a PD hold on every axis."""
    curriculum: Mapping[str, Any] = field(default_factory=_frozen)
    """`CurriculumParams` fields that replace Yu et al.'s defaults."""
    warmup: float = 0.2
    """Share of the steps trained at x0 before the curriculum starts."""
    refill: int = 0
    """Transitions the replay buffer must hold again before the updates resume, after it is
    emptied when the help first reaches x = 0; 0 keeps the buffer."""
    mirror: bool = False
    """Whether the trainer adds each transition's left-right mirror image to the replay buffer
    (`rl.envs.mirror`; the jointed robots' environments give the maps)."""
    learner: Mapping[str, Any] = field(default_factory=_frozen)
    """`DDPGConfig` fields that replace its defaults in this robot's runs; the learner options
    of `train`, `experiment` and `bench learn` override them."""
    walking_threshold: float = 3.0
    """Unassisted distance in 10 s (m) that counts as walking in the experiment."""
    env_kwargs: Mapping[str, Any] = field(default_factory=_frozen)
    """Keyword arguments of the environment in training and evaluation."""
    gait_band: GaitBand | None = None
    """The gait `guidewalk evaluate` judges the robot's policies by."""
    eval_reset_noise: float = 0.02
    """Start noise of every evaluation (the environment's reset_noise_scale): uniform in
    +-this on each joint angle (rad) and velocity (rad/s, m/s), so that no two of the
    evaluation's starts are the same, the compass's included."""
    bench: bool = True
    """Whether `guidewalk bench` offers the robot."""

    def __post_init__(self) -> None:
        if self.robot not in ROBOTS:
            raise ValueError(f"profile of {self.robot!r}, which is not in the robot registry")
        if not 0.0 < self.withdraw <= 1.0:
            raise ValueError(f"withdraw must lie in (0, 1], got {self.withdraw}")
        if self.distance_reward not in ("final", "progress", "none"):
            raise ValueError(f"distance_reward must be final or progress: {self.distance_reward}")
        for name in ("gait_rewards", "deadband", "curriculum", "learner", "env_kwargs"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))


_WITHDRAW_WITHIN_BUDGET = {
    "max_step_fraction": 1.0,
    "zero_tolerance": 0.25,
    "epsilon": 0.25,
    "max_stage_iterations": 1,
}
# The measurements quoted below as infant_planar.md and infant_3d.md are the lab logs in
# docs/experiments/.
_TODDLER = GaitBand(
    leg_length=0.329,  # MIMo's hip-to-sole height standing (guidewalk analyze robot infant)
    speed=(0.25, 0.9),
    cadence=(1.5, 3.5),
    step_length=(0.3, 0.8),
    max_symmetry=0.15,
    # The feet take turns: the evaluation's heel strikes alternate legs in a two-footed hop too,
    # and most infant policies that passed the other criteria hopped (infant_planar.md, "Hops").
    phase=(0.35, 0.65),
    max_flight=0.1,
    min_success=0.9,
    sources="Badaly & Adolph 2008 (first steps about 12 cm growing to 25 cm within months, at "
    "0.25-0.8 m/s); Dusing & Thorpe 2007 (0.82 +- 0.25 m/s at the youngest ages, step length "
    "about half the leg length); symmetry within 0.15 as in adults' clinical norms; Clark, "
    "Whitall & Phillips 1988 (infants' feet alternate at about half a stride's phase from their "
    "first weeks of walking, and a walk has no flight phase)",
)
_TODDLER_3D = replace(
    _TODDLER,
    step_width=(0.08, 0.15),
    max_heading_drift=0.3,
    min_upright=0.9,
    sources=_TODDLER.sources + "; step width: toddlers' base of support of 9-15 cm, 8.8 cm at "
    "the youngest ages (Dusing & Thorpe 2007); a straight heading and an upright torso, as the "
    "paper's walk",
)
_GAIT_TERMS = {"speed": 0.05, "step": 1.0, "swing": 0.5, "flight": 0.1}
"""The gait terms both infants' profiles share (rl/envs/reward_terms.py)."""
_INFANT_LEGS = Legs(("left_thigh", "right_thigh"), (("left_foot",), ("right_foot",)))

_INFANT_PLANAR = RobotProfile(
    "infant-planar",
    "guidewalk/InfantPlanar-v0",
    "rl.envs.legged:InfantPlanarEnv",
    legs=_INFANT_LEGS,
    # Measured on the infant (p+or, help withdrawn linearly over the first 50k of
    # 500k steps, buffer emptied then, seeds 0-2): the farthest unassisted
    # evaluations without a fall went 4.83, 7.50 and 14.31 m with "progress",
    # against 6.70, 2.44 and 2.17 m with "final" (infant_planar.md, "The infant's legs").
    distance_reward="none",
    # How the infant steps, measured on seed 0 at 250k steps (infant_planar.md, "The infant's
    # gait"): with torques at 100 Hz the feet pattered (15-20 touchdowns/s) or galloped, with the
    # swing term too (12/s); servos at 50 Hz with the swing term and the stride-based step walked
    # 2.9 steps/s in steps of 0.55 leg lengths. `single` beside them, with the mirror loss, made 2
    # of 5 seeds take turns at 0.02 and 3 of 5 at 0.05 (the others hopped), with success at 80 % of
    # 20 starts (infant_planar.md, "Against the hop"): not a default, since without the loss no seed
    # hops. `flight` at 0.1 (5 seeds, 139d840) took the no-mirror gaits' bounce from a median 16 %
    # of the time in flight to 9 %, success from 80 % to 85 % and the length symmetry index from
    # 0.29 to 0.24, and gave the first policy in the whole band (1 of 5), for 4.69 m instead of
    # 5.31 (infant_planar.md, "Against the bounce"). `symmetry` at 1.0 (5 seeds, 8d406f5) took
    # the length symmetry index from a median 0.27 to 0.11, success from 90 % to 95 % and the
    # seeds in the band from 1 to 2 (at 0.5: 0.20, 1 of 5; at 2.0 3 of 5 hopped; infant_planar.md,
    # "Against the limp").
    gait_rewards={**_GAIT_TERMS, "symmetry": 1.0},
    # The last touchdown's jump in the observation (`observe_last_step`, which makes `step` and
    # `symmetry` Markov in it) did not help: 3.71 m, success 70 %, 0 of 5 in the band (5 seeds,
    # 2c8798d; infant_planar.md, "The last step in the observation").
    env_kwargs={
        "reset_noise_scale": 0.02,
        "action_mode": "position",
        "control_step": 0.02,
        "reward_targets": {"target_speed": 0.45, "target_step": 0.18, "target_swing": 0.2},
    },
    mirror=True,
    # Yu, Turk & Liu's mirror loss on the actor, at a quarter of their weight and only once the
    # gaits exist. From the start (weight 4) it made the infant hop: 12 of 14 policies landed
    # both feet together (infant_planar.md, "Against the hop"); at 4 from 250k steps it broke
    # the gaits (0 of 5 in the band, "The mirror loss switched on late"). At 1 from 250k (5
    # seeds, 831a03e) it made the limps symmetric: length symmetry index 0.17 -> 0.06, success
    # 90 % -> 100 % of 20 starts, pushed 100 %, 4 of 5 seeds in the band against 1 of 5 without
    # it on the same machine ("A gentle mirror loss, late").
    learner={"mirror_loss": 1.0, "mirror_loss_start": 250_000},
    gait_band=_TODDLER,
    # Every infant round of the logs withdrew the help linearly over the first 50k of 500k
    # steps (its commands give it as --schedule linear --withdraw-steps 50000).
    schedule="linear",
    withdraw=0.1,
    curriculum=_WITHDRAW_WITHIN_BUDGET,
    # The helped transitions' next states carry the parent's forces: an off-policy
    # critic replaying them goes on predicting help that is gone. With the
    # 1M-transition buffer kept (p+or, linear 50k, seed 0), unassisted training
    # episodes lasted 50-130 steps for the next 130k steps; emptied, 300-800
    # within 40k.
    refill=5_000,
)
_INFANT_3D = replace(
    _INFANT_PLANAR,
    robot="infant",
    env_id="guidewalk/Infant-v0",
    entry_point="rl.envs.legged:InfantEnv",
    gait_band=_TODDLER_3D,
    # The 3D scouts (seed 0, infant_3d.md): with servos saturating at 0.3 rad the
    # legs cannot hold the body (ankle stiffness 12.6 N m/rad against m g h ~ 46); at 0.1 rad
    # zero action stands. Exploration noise of 0.1 felled it within a second, 0.05 did not;
    # `alive` pays standing while it learns to. The balance help taught it to lean on the
    # catch (all 58 unassisted evaluations over 1M steps fell, a spotter's deadband too);
    # propulsion alone, withdrawn over 600k of 3M steps, gave the first unassisted walker.
    # `flight` came with the planar terms after session 13's 3D batches had started. Every 3D
    # policy with `swing` at 0.5 scurried (5.6-8 steps/s: `alive` paid more than the short
    # swings cost); `swing` at 2.0 with `width` and `heading` (3 seeds of `infant`, 3M steps,
    # 393055e) took the cadence to 3.3-4.9 steps/s and the base of support from 0.14-0.42 m to
    # 0.08-0.10 m, and the median best policy from 0.41 m (at 1.8M steps) to 2.68 m, 35 % of
    # 20 starts (infant_3d.md, "A scout against the scurry"); untried on `mimo`, which inherits
    # them. `symmetry` came after and is untried in 3D.
    gait_rewards={**_GAIT_TERMS, "alive": 0.1, "swing": 2.0, "width": 0.05, "heading": 0.05},
    env_kwargs={**_INFANT_PLANAR.env_kwargs, "saturation_angle": 0.1},
    # The 3D rounds of infant_3d.md had the mirror loss from the start (weight 4), and hopped (4
    # of 4); without it a scout (3 seeds, 1M steps, help gone at 200k) had no walker
    # (infant_planar.md, "Against the hop"). The plane's gentle late loss (1 from 1M, 3 seeds)
    # shrank every seed's episodes from 120-180 control steps to 27-54 within 50k steps, and
    # no start went without a fall after it to 1.4M (infant_3d.md, "The plane's late mirror
    # loss in 3D").
    learner={"gaussian_sigma": 0.05},
    x0=(0.0, 1.0),
    withdraw=0.2,
)

PROFILES: Mapping[str, RobotProfile] = MappingProxyType(
    {
        p.robot: p
        for p in (
            RobotProfile(
                "compass",
                "guidewalk/Compass-v0",
                "rl.envs.compass:CompassEnv",
                target_speed=0.8,  # the virtual-gravity compass walks at about 0.8 m/s
                # A walking compass's hip never reaches its standing height (l + r = 1.02 m in
                # the environment): in the virtual-gravity gait it vaults between 0.974 m at
                # double support and 1.02 m at mid-stance. Held two-sided at 1.0 m, the PD would
                # push it up and down by more than its weight through every step, dynamics the
                # unassisted walker does not have; so the parent only holds the hip up, from
                # below 0.97 m (legs about 0.6 rad apart), and leaves a walking gait alone.
                balance=(0.97, True),
                # Yu's parameters assume thousands of iterations: steps of at most 10 % of |x|
                # need about 90 searches to reach |x| < 1e-4 |x0|, while 100k steps at
                # eval_every = 5000 give 19. The compass needs the help gone early: DDPG learns
                # to lean on the balance "catch", and only unassisted training makes a gait. So
                # a search may step straight to x = 0, one runs after every iteration (the
                # retain level still guards each step down), and |x| below a quarter of |x0|
                # counts as none. Steps of half |x| gave 6.9, 6.0, 8.1 m on seeds 0-2 (mujoco
                # 4.0); tolerances of 0.05 and 0.1 |x0| let the search stall at |x| ~ 0.2 |x0|,
                # where the policy still needs the catch.
                curriculum=_WITHDRAW_WITHIN_BUDGET,
                # The curriculum may start after the first iteration (5k of 100k steps); its
                # reference return is measured then, or later while it is not yet positive.
                # With 10 % instead, seed 1 walked at best 4.4 m rather than 9.9 m (mujoco 4.0).
                warmup=0.05,
                walking_threshold=7.65,  # the virtual-gravity walker's (guidewalk baseline)
                # Harnack's reward pays the distance at the episode's end, which a learner
                # discounting by 0.99 at 100 Hz barely sees: DDPG p+or's gaits stepped at the
                # passive gait's length but too slowly (seeds 0-4: 5.11, 9.87, 3.79, 7.77, 3.19 m,
                # 1 of 5 in the band; README). Paid densely, the passive gait's speed (0.79 m/s,
                # `rl.envs.compass.PASSIVE_GAIT_TARGETS`) at 0.03 a step gave 6.65, 6.83, 7.80,
                # 10.27, 9.41 m, all from 20 of 20 starts, 4 of 5 in the band (seeds 5-9: median
                # 7.13 m, 3 of 5; over 10 seeds 7.28 m and 7 in the band, against 5.15 m and 3);
                # at 0.01, 6.60 m and 3 of 5; the distance paid as it accrues, 5.53 m, 2 of 5.
                gait_rewards={"speed": 0.03},
                # Trained from one start, the learners' gaits held from that start only: with
                # the evaluation's start noise, p+or's best policies (100k steps, DDPG and TD3)
                # fell from all 5 starts in all but one evaluation on seeds 0-2. The
                # virtual-gravity walker walks 7.65 m from all 20 of these starts.
                env_kwargs={"reset_noise_scale": 0.02},
                gait_band=GaitBand(
                    leg_length=1.0,
                    step_length=(0.8 * HARNACK_PASSIVE_STEP, 1.2 * HARNACK_PASSIVE_STEP),
                    step_period=(0.8 * HARNACK_PASSIVE_PERIOD, 1.2 * HARNACK_PASSIVE_PERIOD),
                    sources="within 20 % of the passive gait that the virtual-gravity baseline "
                    "emulates: `guidewalk analyze compass --params harnack --slope 0.07` gives "
                    "step length 0.5895 m and period 0.7485 s",
                ),
            ),
            _INFANT_PLANAR,
            # In 3D the infant learns as in the plane; what it adds is judged by the band.
            _INFANT_3D,
            replace(
                _INFANT_3D,
                robot="mimo",
                env_id="guidewalk/MIMo-v0",
                entry_point="rl.envs.legged:MIMoEnv",
                legs=Legs(
                    ("left_upper_leg", "right_upper_leg"),
                    (("left_foot", "left_toes"), ("right_foot", "right_toes")),
                ),
            ),
            RobotProfile(
                "bolt",
                "guidewalk/Bolt-v0",
                "rl.envs.legged:BoltEnv",
                legs=Legs(
                    ("FL_UPPER_LEG", "FR_UPPER_LEG"), (("geom:left_foot",), ("geom:right_foot",))
                ),
            ),
        )
    }
)
"""The profiles by robot name. talos_legs has none on purpose: its 12 joints and 1.3 m legs have
had no environment tuned for them, so it is left to the analysis commands."""


def profile(robot: str) -> RobotProfile:
    """The profile of `robot`; NoProfileError (one line, exit 2 in the CLI) for a registry robot
    without one or an unknown name."""
    if robot in PROFILES:
        return PROFILES[robot]
    if robot in ROBOTS:
        raise NoProfileError(
            f"{robot} has no learning profile (rl.profiles), so it cannot be trained or "
            f"evaluated; `guidewalk analyze robot {robot}` still works. Robots with one: "
            f"{', '.join(PROFILES)}"
        )
    raise NoProfileError(f"unknown robot {robot!r}; choose from {', '.join(PROFILES)}")
