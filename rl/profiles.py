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
    min_double_support: float | None = None
    """Smallest share of time with both feet on the ground."""
    max_swing_height: float | None = None
    """Highest a swinging sole may rise above the ground (the median swing's peak), in leg
    lengths: a step, not a kick."""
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
    fine_tune_learner: Mapping[str, Any] = field(default_factory=_frozen)
    """`DDPGConfig` fields that replace `learner`'s in a run that starts from a policy
    (`TrainConfig.init`), where a run's own learner options leave them at `learner`'s."""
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
        for name in (
            "gait_rewards",
            "deadband",
            "curriculum",
            "learner",
            "fine_tune_learner",
            "env_kwargs",
        ):
            object.__setattr__(self, name, _frozen(getattr(self, name)))


_WITHDRAW_WITHIN_BUDGET = {
    "max_step_fraction": 1.0,
    "zero_tolerance": 0.25,
    "epsilon": 0.25,
    "max_stage_iterations": 1,
}
# Each setting's reason in brief, with the heading of the entry in the lab logs of
# docs/experiments/ (compass.md, infant_planar.md, infant_3d.md) that holds its rounds.
_TODDLER = GaitBand(
    leg_length=0.329,  # MIMo's hip-to-sole height standing (guidewalk analyze robot infant)
    speed=(0.25, 0.9),
    cadence=(1.5, 3.5),
    step_length=(0.3, 0.8),
    max_symmetry=0.15,
    # The feet take turns: the evaluation's heel strikes alternate legs in a two-footed hop too,
    # and most infant policies that passed the other criteria hopped (infant_planar.md, "Hops:
    # the band had a hole").
    phase=(0.35, 0.65),
    # A toddler has both feet down about a third of the cycle and is never in flight.
    max_flight=0.02,
    min_double_support=0.15,
    max_swing_height=0.3,
    min_success=0.9,
    sources="Badaly & Adolph 2008 (first steps about 12 cm growing to 25 cm within months, at "
    "0.25-0.8 m/s); Dusing & Thorpe 2007 (0.82 +- 0.25 m/s at the youngest ages, step length "
    "about half the leg length); symmetry within 0.15 as in adults' clinical norms; Clark, "
    "Whitall & Phillips 1988 (infants' feet alternate at about half a stride's phase from their "
    "first weeks of walking, and a walk has no flight phase); double support: stance about 68 % of "
    "the cycle at one year, so both feet down about 36 % (Sutherland, Olshen, Cooper & Woo 1980), "
    "longer in novice walkers (Hallemans et al. 2005); swing height at most 0.3 leg lengths: a "
    "toddler steps high, but a foot kicked up to the horizontal rises about half a leg",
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
    # The distance paid as it accrues beat Harnack's final payment (median 7.50 m against 2.44 m;
    # infant_planar.md, "Earlier: the infant's distance target"); since b34268d `speed` pays it.
    distance_reward="none",
    # `swing` and the stride-based `step` made the feet step instead of patter (infant_planar.md,
    # "What made the infant step"); `flight` took the bounce from 16 % to 9 % ("Against the
    # bounce"); `symmetry` at 1.0 took the length index 0.27 -> 0.11 ("Against the limp").
    gait_rewards={**_GAIT_TERMS, "symmetry": 1.0},
    # `observe_last_step` stays off: it did not help (0 of 5 in the band; infant_planar.md, "The
    # last step in the observation").
    env_kwargs={
        "reset_noise_scale": 0.02,
        "action_mode": "position",
        "control_step": 0.02,
        "reward_targets": {"target_speed": 0.45, "target_step": 0.18, "target_swing": 0.2},
    },
    mirror=True,
    # Yu, Turk & Liu's mirror loss at a quarter of their weight, once the gaits exist: 4 of 5
    # seeds in the band (infant_planar.md, "A gentle mirror loss, late"); from the start it made
    # the infant hop ("Against the hop"), at 4 from 250k it broke the gaits.
    learner={"mirror_loss": 1.0, "mirror_loss_start": 250_000},
    gait_band=_TODDLER,
    # Every infant round of the logs withdrew the help linearly over the first 50k of 500k
    # steps (its commands give it as --schedule linear --withdraw-steps 50000).
    schedule="linear",
    withdraw=0.1,
    curriculum=_WITHDRAW_WITHIN_BUDGET,
    # The helped transitions' next states carry the parent's forces, which a critic replaying
    # them goes on predicting: emptied, the episodes recover within 40k steps (infant_planar.md,
    # "Earlier: the infant's distance target").
    refill=5_000,
)
_INFANT_3D = replace(
    _INFANT_PLANAR,
    robot="infant",
    env_id="guidewalk/Infant-v0",
    entry_point="rl.envs.legged:InfantEnv",
    gait_band=_TODDLER_3D,
    # Servos saturating at 0.1 rad stand, noise 0.05 and `alive` let the learner stay up
    # (infant_3d.md, "A body that can stand"); `swing` 2.0, `width`, `heading` stopped the scurry,
    # the straddle and the turn ("A scout against the scurry"); untried on `mimo`.
    gait_rewards={**_GAIT_TERMS, "alive": 0.1, "swing": 2.0, "width": 0.05, "heading": 0.05},
    # The step phase lets a policy clone the stepping controller (infant_3d.md, "Cloning the
    # controller").
    env_kwargs={
        **_INFANT_PLANAR.env_kwargs,
        "saturation_angle": 0.1,
        "observe_step_phase": True,
    },
    # No mirror loss in 3D: from the start it made every 3D policy hop (infant_planar.md, "Hops"),
    # and the plane's late loss broke every seed's gait (infant_3d.md, "The plane's late mirror
    # loss in 3D").
    learner={"gaussian_sigma": 0.05},
    # A policy cloned from the stepping controller falls under the exploration noise a learner
    # from scratch needs; its critic learns its values before the actor moves, in small steps,
    # held near the clone (infant_3d.md, "Fine-tuning the clone").
    fine_tune_learner={
        "gaussian_sigma": 0.01,
        "actor_start": 10_000,
        "actor_lr": 1e-4,
        "prior_loss": 4.0,
    },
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
                # The walking hip vaults between 0.974 m and 1.02 m (its standing height): held
                # two-sided, the PD would push it through every step, so the parent only holds it
                # up from below 0.97 m and leaves a walking gait alone.
                balance=(0.97, True),
                # Yu's 10 % steps need about 90 searches, 100k steps give 19: a search may step
                # straight to x = 0 after every iteration, and below a quarter of |x0| counts as
                # none (compass.md, "The four models, 5 seeds, one evaluation start").
                curriculum=_WITHDRAW_WITHIN_BUDGET,
                # The curriculum may start after the first iteration (5k of 100k steps); its
                # reference return is measured then, or later while it is not yet positive.
                # With 10 % instead, seed 1 walked at best 4.4 m rather than 9.9 m (mujoco 4.0).
                warmup=0.05,
                walking_threshold=7.65,  # the virtual-gravity walker's (guidewalk baseline)
                # Harnack's reward pays the distance at the episode's end, and DDPG's gaits came
                # out too slow; the passive gait's speed paid densely at 0.03 put 4 of 5 seeds in
                # the band, 7.28 m over 10 seeds (compass.md, "A speed term").
                gait_rewards={"speed": 0.03},
                # Trained from one start, the gaits held from that start only (compass.md,
                # "Re-measured: Model p+or from 20 perturbed starts").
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
