"""Commands of the learning layer: `baseline compass`, `bench env`, and `--mujoco` on
`analyze compass` (the MuJoCo walk lives here, so the analytic layer below need not know it)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from rl.learning.config import TrainConfig
    from rl.learning.ddpg import DDPGConfig

__all__ = ["register"]


def register(
    subparsers: argparse._SubParsersAction,
    common: argparse.ArgumentParser,
    parsers: dict[str, argparse.ArgumentParser],
) -> None:
    robots = parsers["robots"]
    robots.set_defaults(run=_with_env_ids(robots.get_default("run")))
    compass = parsers["analyze compass"]
    compass.add_argument(
        "--mujoco",
        action="store_true",
        help="also walk the cycle passively in MuJoCo (guidewalk/Compass-v0) from its fixed point",
    )
    compass.set_defaults(
        run=_with_mujoco(compass.get_default("run")),
        render=_render_with_mujoco(compass.get_default("render")),
    )

    baseline = subparsers.add_parser("baseline", help="model-based baselines")
    targets = baseline.add_subparsers(dest="target", required=True, metavar="TARGET")
    vg = targets.add_parser(
        "compass",
        parents=[common],
        help="Asano's virtual-gravity walker (harnack preset, flat ground, 10 s)",
    )
    vg.add_argument("--virtual-slope", type=float, default=0.07, help="virtual slope (rad)")
    vg.set_defaults(run=_baseline_compass)

    bench = subparsers.add_parser("bench", help="benchmarks (figures, not pass/fail)")
    kinds = bench.add_subparsers(dest="kind", required=True, metavar="KIND")
    env = kinds.add_parser(
        "env",
        parents=[common],
        help="env steps/s with random actions against the physics alone, and their ratio",
    )
    env.add_argument("--robot", default="infant-planar", choices=_bench_robots())
    env.add_argument("--steps", type=int, default=20_000, help="env steps per run")
    env.add_argument(
        "--repeats", type=int, default=5, help="runs of each kind; the fastest of each counts"
    )
    env.add_argument("--seed", type=int, default=0, help="seed of the random actions")
    env.set_defaults(run=_bench_env)
    train = subparsers.add_parser(
        "train",
        parents=[common],
        help="train DDPG with the parent system and an assistance schedule",
        description="Train DDPG on a robot's walking environment. The learning curve (unassisted "
        "evaluations) goes to DIR/progress.csv and DIR/tensorboard, checkpoints to "
        "DIR/checkpoint.pt, the final policy to DIR/policy.pt, the resolved configuration to "
        "DIR/config.json. With --seeds, the seeds train together in one batch (one process, "
        "their networks stacked; each seed's run as it would be alone) and seed S writes those "
        "files to DIR/seed<S>/. Options left out take --config's values, else the defaults "
        "shown.",
    )
    train.add_argument(
        "--config",
        type=Path,
        help="a run's config.json to train again (the options given override its fields)",
    )
    _option(train, "--robot", "compass", help="robot name (see `guidewalk robots`)")
    _option(train, "--reward", "or", help="reward preset: or, for, or+for")
    _option(train, "--automaton", "harnack", help="automaton of the orthant reward")
    _option(
        train,
        "--parent",
        "tuned",
        choices=("tuned", "none"),
        help="tuned: the parent system's PD help; none: no help",
    )
    train.add_argument(
        "--schedule-param",
        action="append",
        type=_param,
        metavar="NAME=VALUE",
        help="a schedule argument, e.g. half_life=20000 or retain_threshold=0.7 (repeatable)",
    )
    _option(
        train,
        "--refill",
        None,
        type=int,
        help="once the help is gone, empty the replay buffer and update again after this many "
        "transitions; 0 keeps the buffer (default: the robot's profile, rl.profiles)",
    )
    _option(train, "--steps", 100_000, type=int, help="environment steps")
    _option(train, "--seed", 0, type=int)
    train.add_argument(
        "--seeds",
        metavar="SEEDS",
        help="train several seeds at once: N (0..N-1), A-B, or a comma list such as 0,2,5; "
        "seed S's run goes to --out/seed<S>/ (--resume continues them all)",
    )
    train.add_argument(
        "--workers",
        type=int,
        default=1,
        help="with --seeds: processes to split the seeds over, one batch each (a batch trains "
        "on one core; default: 1, one batch)",
    )
    _option(train, "--eval-every", 5_000, type=int)
    _option(train, "--checkpoint-every", 20_000, type=int)
    _add_learner_options(train)
    train.add_argument("--out", type=Path, required=True, help="run folder")
    runs = train.add_mutually_exclusive_group()
    runs.add_argument(
        "--resume",
        action="store_true",
        help="continue the run in --out from its checkpoint to --steps",
    )
    runs.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the run that --out holds (without it, train refuses such a folder)",
    )
    train.add_argument("--no-progress", action="store_true", help="no progress bar")
    train.set_defaults(run=_train)

    evaluate = subparsers.add_parser(
        "evaluate",
        parents=[common],
        help="a trained policy's gait from many perturbed starts, against the robot's gait band",
        description="Unassisted rollouts of a run's policy from --episodes perturbed starts "
        "(the robot profile's start noise): per episode and as medians, distance, speed, "
        "cadence, step length (also over leg length), Froude number, double support, "
        "symmetry indices, step-period CV, cost of transport and success (10 s without a fall "
        "and at least 1 m), with the verdict of the robot's gait band naming the criteria "
        "that fail. Given the folder of `train --seeds`, every seed's run from the same "
        "starts: a row of medians per seed, then the median, interquartile range and "
        "bootstrap 95 %% interval over the seeds, and how many seeds fail each criterion.",
    )
    evaluate.add_argument(
        "run_dir", type=Path, help="a training run's folder, or a folder of seed<S>/ runs"
    )
    evaluate.add_argument("--episodes", type=int, default=20, help="perturbed starts")
    evaluate.add_argument("--seed", type=int, default=0, help="seed of the first start")
    evaluate.add_argument(
        "--push",
        type=float,
        default=0.0,
        metavar="P",
        help="push the pelvis with an impulse of P N s at a random time in [2, 8] s, "
        "forward and backward in turn",
    )
    _add_best(evaluate)
    evaluate.set_defaults(run=_evaluate, render=_render_evaluation)
    experiment = subparsers.add_parser(
        "experiment",
        parents=[common],
        help="the paper's four models (p+or, or, p+for, for) over seeds: table and figure",
    )
    experiment.add_argument("--robot", default="compass", help="robot name (default: compass)")
    experiment.add_argument("--seeds", type=int, default=5, help="seeds 0..K-1 per model")
    experiment.add_argument("--steps", type=int, default=100_000, help="steps per run")
    experiment.add_argument(
        "--models",
        default="p+or,or,p+for,for",
        help="comma-separated models to run: the paper's four, and sb3 for Stable-Baselines3's "
        "TD3 on Model_or's environment and reward without a parent, one seed at a time "
        "(default: p+or,or,p+for,for)",
    )
    experiment.add_argument(
        "--eval-every", type=int, default=5_000, help="steps between unassisted evaluations"
    )
    _add_learner_options(experiment)
    experiment.add_argument(
        "--threshold",
        type=float,
        help="unassisted distance in 10 s (m) that counts as walking (default: the robot's)",
    )
    experiment.add_argument(
        "--backend",
        default="local",
        choices=("local", "ray"),
        help="local: a process pool on this machine; ray: Ray tasks, for more than one machine",
    )
    experiment.add_argument(
        "--no-batch",
        dest="batch",
        action="store_false",
        help="one process (or Ray task) per run, instead of one per model training its seeds "
        "together (`train --seeds`)",
    )
    experiment.add_argument("--workers", type=int, help="local processes (default: cores)")
    experiment.add_argument("--address", help="Ray cluster address (default: a local instance)")
    experiment.add_argument("--out", type=Path, required=True)
    replace_or_resume = experiment.add_mutually_exclusive_group()
    replace_or_resume.add_argument(
        "--overwrite", action="store_true", help="replace the runs that --out already holds"
    )
    replace_or_resume.add_argument(
        "--resume",
        action="store_true",
        help="continue the runs that --out holds (from their checkpoints to --steps; finished "
        "ones are evaluated again) and train the rest: an interrupted experiment, a model's "
        "runs made by `train --seeds` with the same options, or more seeds than --out holds",
    )
    experiment.set_defaults(run=_experiment, render=_render_experiment)

    bench_train = kinds.add_parser(
        "train",
        parents=[common],
        help="DDPG update throughput against Stable-Baselines3's DDPG at identical settings",
    )
    bench_train.add_argument("--robot", default="infant-planar", help="robot name")
    bench_train.add_argument("--net", default="400,300", help="hidden layer widths")
    bench_train.add_argument(
        "--steps", type=int, default=3000, help="timed training steps of each implementation"
    )
    bench_train.add_argument(
        "--seeds",
        type=int,
        default=1,
        metavar="K",
        help="also time K learners trained together (`train --seeds`): aggregate steps/s, "
        "ratio to one learner, FLOP share, peak memory and full replay-buffer bytes",
    )
    bench_train.set_defaults(run=_bench_train)
    bench_learn = kinds.add_parser(
        "learn",
        parents=[common],
        help="this learner against Stable-Baselines3's TD3: best policies from 20 starts, "
        "median over seeds",
        description="Train guidewalk's learner (as `train` would, with the options below) and "
        "SB3's TD3 (64-64, noise 0.1, learning_starts 1000, no parent) on the same environment, "
        "reward, budget and seeds 0..K-1; each run's best policy is evaluated unassisted from "
        "20 perturbed starts. Figures, not pass/fail.",
    )
    bench_learn.add_argument("--robot", default="compass", help="robot name")
    bench_learn.add_argument("--seeds", type=int, default=3, help="seeds 0..K-1")
    bench_learn.add_argument("--steps", type=int, default=100_000, help="steps per run")
    bench_learn.add_argument("--reward", default="or", help="reward preset: or, for, or+for")
    bench_learn.add_argument(
        "--parent", default="none", choices=("tuned", "none"), help="guidewalk's run's parent"
    )
    _add_learner_options(bench_learn)
    bench_learn.set_defaults(run=_bench_learn)
    demo = subparsers.add_parser(
        "demo",
        parents=[common],
        help="the main job: passive-gait analysis, then Model p+or trained on the compass walker",
    )
    demo.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    demo.add_argument("--steps", type=int, default=100_000, help="training steps")
    demo.add_argument("--seed", type=int, default=0)
    demo.set_defaults(run=_demo, render=_render_demo)
    parsers["demo"] = demo
    view = subparsers.add_parser(
        "view",
        parents=[common],
        help="replay a rollout (or a robot's pose) in meshcat, as HTML or as a video",
        description="Replay the unassisted rollout of a training run's final policy, or a robot's "
        "standing pose (or a trajectory of its configurations), in the live meshcat viewer; "
        "--html and --video write files instead.",
    )
    view.add_argument("run_dir", type=Path, nargs="?", help="a training run's folder")
    view.add_argument("--robot", help="show this robot instead of a run (see `guidewalk robots`)")
    view.add_argument(
        "--trajectory",
        type=Path,
        help="with --robot: Pinocchio configurations q, one per row (.npy, .csv or text)",
    )
    view.add_argument("--dt", type=float, default=0.01, help="trajectory sample spacing (s)")
    view.add_argument(
        "--assistance",
        type=_pair,
        metavar="BALANCE,PROPULSION",
        help="replay with the run's parent system at this strength (drawn as an arrow)",
    )
    view.add_argument("--seed", type=int, default=0, help="the start, as evaluate --seed")
    _add_best(view)
    view.add_argument("--html", type=Path, help="write a standalone HTML animation")
    view.add_argument("--video", type=Path, help="write a GIF or MP4 (MuJoCo offscreen)")
    view.add_argument(
        "--filmstrip",
        type=Path,
        help="write a PNG of --frames frames side by side, 1/--fps s apart from --start",
    )
    view.add_argument(
        "--fps", type=float, help="frames per second (default: 25 in a video, 10 in a filmstrip)"
    )
    view.add_argument("--frames", type=int, default=8, help="filmstrip frames")
    view.add_argument("--start", type=float, default=3.0, help="filmstrip start (s)")
    view.add_argument(
        "--size", help="frame WIDTHxHEIGHT in pixels (default: 640x480 video, 240x320 filmstrip)"
    )
    view.add_argument(
        "--camera", choices=("side", "front"), default="side", help="camera of video and filmstrip"
    )
    view.add_argument("--no-wait", action="store_true", help="live viewer: do not wait for Ctrl-C")
    view.set_defaults(run=_view)
    figures = subparsers.add_parser(
        "figures",
        parents=[common],
        help="a training run's figures: learning curve, assistance, orthant timeline, phases",
    )
    figures.add_argument("run_dir", type=Path, help="a training run's folder")
    figures.add_argument("--out", type=Path, required=True, help="folder for the PNG files")
    figures.add_argument("--seed", type=int, default=0, help="seed of the unassisted rollout")
    _add_best(figures)
    figures.set_defaults(run=_figures)
    parsers.update(
        {
            "baseline compass": vg,
            "bench env": env,
            "bench train": bench_train,
            "bench learn": bench_learn,
            "train": train,
            "evaluate": evaluate,
            "experiment": experiment,
            "view": view,
            "figures": figures,
        }
    )


def _with_mujoco(run):
    def run_with_mujoco(args: argparse.Namespace) -> dict[str, Any]:
        result = run(args)
        if args.mujoco:
            from rl.envs.compass_check import passive_mujoco_walk

            result["mujoco"] = passive_mujoco_walk(*args.analysed)
        return result

    return run_with_mujoco


def _render_with_mujoco(render):
    def render_with_mujoco(result: dict[str, Any]) -> str:
        text = render(result)
        if "mujoco" not in result:
            return text
        walk = result["mujoco"]
        width = max(map(len, walk))
        lines = [
            f"  {key.ljust(width)}  {value:.6g}"
            if isinstance(value, float)
            else f"  {key.ljust(width)}  {value}"
            for key, value in walk.items()
        ]
        return "\n".join([text, "MuJoCo passive walk:", *lines])

    return render_with_mujoco


def _baseline_compass(args: argparse.Namespace) -> dict[str, Any]:
    from rl.learning.baselines import compass_baseline

    return compass_baseline(virtual_slope=args.virtual_slope)


def _bench_robots() -> tuple[str, ...]:
    from rl.profiles import PROFILES

    return tuple(name for name, p in PROFILES.items() if p.bench)


def _with_env_ids(run):
    """`guidewalk robots` with each robot's environment id from its profile (None: not
    trainable)."""

    def run_with_env_ids(args: argparse.Namespace) -> dict[str, Any]:
        from rl.profiles import PROFILES

        result = run(args)
        for robot in result["robots"]:
            p = PROFILES.get(robot["name"])
            robot["env_id"] = p.env_id if p else None
        return result

    return run_with_env_ids


def _bench_env(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.bench import benchmark
    from rl.profiles import profile

    p = profile(args.robot)  # the environment as the profile trains it
    return {
        "robot": args.robot,
        "env_id": p.env_id,
        **benchmark(
            p.env_id, steps=args.steps, repeats=args.repeats, seed=args.seed, **p.env_kwargs
        ),
    }


_TRAIN_FIELDS = (
    "robot",
    "mirror",
    "reward",
    "distance_reward",
    "automaton",
    "parent",
    "schedule",
    "withdraw_steps",
    "refill",
    "x0",
    "steps",
    "seed",
    "eval_every",
    "checkpoint_every",
    "select_top",
)
"""`train` options that set the TrainConfig field of their name."""


def _option(parser: argparse.ArgumentParser, flag: str, default: Any, **kwargs: Any) -> None:
    """An option whose default shows in --help but is applied only when neither the user nor
    --config gives a value (argparse's default is None, so a given option is told apart)."""
    shown = (
        "" if default is None or "default" in kwargs.get("help", "") else f" (default: {default})"
    )
    kwargs["help"] = kwargs.get("help", "") + shown
    parser.add_argument(flag, default=None, **kwargs)
    _DEFAULTS[flag.lstrip("-").replace("-", "_")] = default


_DEFAULTS: dict[str, Any] = {}


def _train_config(args: argparse.Namespace) -> TrainConfig:
    """The run `train` was asked for: --config's fields (or TrainConfig's defaults), then the
    defaults of the options, then the options given."""
    import json

    from rl.learning.config import TrainConfig

    given = {name: getattr(args, name) for name in _TRAIN_FIELDS if getattr(args, name) is not None}
    if args.schedule_param is not None:
        given["schedule_params"] = dict(args.schedule_param)
    learner = (
        args.net,
        args.learning_starts,
        args.final_init,
        args.mirror_loss,
        args.mirror_loss_start,
        args.noise,
    )
    if args.config is None:
        defaults = {k: v for k, v in _DEFAULTS.items() if k in _TRAIN_FIELDS and v is not None}
        fields = {**defaults, **given}
        return TrainConfig(
            **fields,
            **_profile_overrides(args, TrainConfig(robot=fields["robot"])),
            ddpg=_ddpg(args, fields["robot"]),
        )
    try:
        data = json.loads(args.config.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"--config {args.config}: no such file") from None
    except json.JSONDecodeError as exc:
        raise ValueError(f"--config {args.config} is not JSON: {exc}") from None
    config = TrainConfig.from_dict(data)
    if args.td3 or any(option is not None for option in learner):
        given["ddpg"] = _ddpg(args, given.get("robot", config.robot))
    given.update(_profile_overrides(args, config))
    if "gait_rewards" in given:  # the run's weights, made again from its preset and the terms
        given["rewards"] = None
    return config.updated(given)


def _profile_overrides(args: argparse.Namespace, config: TrainConfig) -> dict[str, Any]:
    """The TrainConfig fields that --deadband, --gait-reward and --env set, the last two over
    `config`'s terms and environment arguments; {} for options not given."""
    from rl.envs.reward_terms import TERMS
    from rl.learning.config import PRESET_TERMS

    fields: dict[str, Any] = {}
    if args.deadband is not None:
        fields["deadband"] = dict(args.deadband)
    if args.gait_reward is not None:
        for term, _ in args.gait_reward:
            if term in PRESET_TERMS or term not in TERMS:
                raise ValueError(
                    f"--gait-reward {term}: a gait term is one of "
                    f"{', '.join(t for t in TERMS if t not in PRESET_TERMS)} (the preset's terms "
                    f"are set by --reward and --distance-reward)"
                )
        terms = {**config.gait_terms(), **dict(args.gait_reward)}
        fields["gait_rewards"] = {term: w for term, w in terms.items() if w != 0}
    if args.env is not None:
        fields["env_kwargs"] = {**config.env_kwargs, **dict(args.env)}
    return fields


def _train(args: argparse.Namespace) -> dict[str, Any]:
    from rl.learning.run_dir import RunDir
    from rl.learning.trainer import parse_seeds, train, train_seeds

    if args.seeds is not None:
        if args.seed is not None:
            raise ValueError("give either --seed or --seeds")
        seeds = parse_seeds(args.seeds)
        runs = train_seeds(
            _train_config(args),
            seeds,
            args.out,
            resume=args.resume,
            progress=not args.no_progress,
            overwrite=args.overwrite,
            workers=args.workers,
        )
        return {
            "out": str(args.out),
            "runs": [
                {"seed": seed, "out": str(RunDir.seed_folder(args.out, seed)), **last}
                for seed, last in runs.items()
            ],
        }
    if args.workers != 1:
        raise ValueError("--workers splits --seeds over processes: give --seeds")
    config = _train_config(args)
    last = train(
        config,
        args.out,
        resume=args.resume,
        progress=not args.no_progress,
        overwrite=args.overwrite,
    )
    return {"out": str(args.out), **last}


def _add_learner_options(parser: argparse.ArgumentParser) -> None:
    """The options of `train`, `experiment` and `bench learn` that shape how each run learns."""
    from controllers.schedules import SCHEDULES

    parser.add_argument(
        "--schedule",
        choices=tuple(SCHEDULES),
        help="how the parent's help is withdrawn (default: the robot's profile, rl.profiles; "
        "the learner-centred curriculum in most)",
    )
    parser.add_argument(
        "--x0",
        type=_pair,
        metavar="BALANCE,PROPULSION",
        help="initial help, as multiples of the tuned gains (default: the robot's profile; "
        "1,1 in most)",
    )
    parser.add_argument(
        "--withdraw-steps",
        type=int,
        help="linear schedule: steps until the help is gone; exponential: until 1 %% is left "
        "(default: the robot's profile's share of --steps, 80 %% in most)",
    )
    parser.add_argument(
        "--distance-reward",
        choices=("final", "progress", "none"),
        help="pay the distance walked at the episode's end (Harnack) or step by step as it "
        "accrues (default: the robot's profile, rl.profiles)",
    )
    parser.add_argument(
        "--select-top",
        type=int,
        metavar="K",
        help="when training ends, evaluate the policies of the K best evaluations again from "
        "20 other starts and keep the best of those as best_policy.pt; 0 keeps the best "
        "evaluation's (default: 5)",
    )
    parser.add_argument(
        "--mirror",
        action=argparse.BooleanOptionalAction,
        help="add each transition's left-right mirror image to the replay buffer (default: "
        "the robot's profile)",
    )
    parser.add_argument(
        "--deadband",
        action="append",
        type=_param,
        metavar="AXIS=VALUE",
        help="the parent leaves this balance error alone and catches beyond it, e.g. roll=0.05 "
        "(rad) or height=0.03 (m); repeatable (default: the robot's profile)",
    )
    parser.add_argument(
        "--gait-reward",
        action="append",
        type=_param,
        metavar="TERM=WEIGHT",
        help="a reward term added to the preset, over the robot's profile (rl.envs.reward_terms; "
        "e.g. alive=0.1; 0 drops one of the profile's); repeatable",
    )
    parser.add_argument(
        "--env",
        action="append",
        type=_param,
        metavar="NAME=VALUE",
        help="an argument of the environment, over the robot's profile (e.g. "
        "saturation_angle=0.1; see the environment's docstring); repeatable",
    )
    parser.add_argument("--net", help="hidden layer widths, e.g. 400,300 (default: 64,64)")
    parser.add_argument(
        "--noise", type=float, metavar="SIGMA", help="Gaussian exploration noise (default: 0.1)"
    )
    parser.add_argument(
        "--td3",
        action="store_true",
        help="TD3's refinements: twin critics, target policy smoothing, delayed actor",
    )
    parser.add_argument(
        "--learning-starts",
        type=int,
        help="steps of random actions before the updates start (default: 100; SB3's TD3 1000)",
    )
    parser.add_argument(
        "--final-init",
        choices=("lillicrap", "fan-in"),
        help="final layers in U[-3e-3, 3e-3] (Lillicrap's DDPG, the default) or fan-in as the "
        "other layers (TD3, SB3)",
    )
    parser.add_argument(
        "--mirror-loss",
        type=float,
        metavar="W",
        help="weight of Yu, Turk & Liu's mirror-symmetry loss on the actor, W mean "
        "|mu(s) - M mu(M s)|^2 (they use 4; 0: off; default: the robot's profile, rl.profiles); "
        "needs a robot with mirror maps",
    )
    parser.add_argument(
        "--mirror-loss-start",
        type=int,
        metavar="STEPS",
        help="environment steps before which the mirror loss is off, so that a seed finds a "
        "gait first (default: the robot's profile, e.g. 250000 for infant-planar; else 0)",
    )


def _learner_config(args: argparse.Namespace, **fields: Any) -> TrainConfig:
    """The TrainConfig of `experiment` and `bench learn`: `fields` and the learner options."""
    from rl.learning.config import TrainConfig

    return TrainConfig(
        schedule=args.schedule,
        x0=args.x0,
        withdraw_steps=args.withdraw_steps,
        distance_reward=args.distance_reward,
        mirror=args.mirror,
        **({} if args.select_top is None else {"select_top": args.select_top}),
        **_profile_overrides(args, TrainConfig(robot=fields["robot"])),
        ddpg=_ddpg(args, fields["robot"]),
        **fields,
    )


def _ddpg(args: argparse.Namespace, robot: str) -> DDPGConfig:
    """The learner of `train` and `experiment`: the robot's (`default_learner`) under the
    learner options given; with --td3, TD3's refinements."""
    from rl.learning.config import default_learner

    options: dict[str, Any] = {}
    if args.net is not None:
        options["hidden"] = _widths(args.net)
    if args.learning_starts is not None:
        options["learning_starts"] = args.learning_starts
    if args.final_init is not None:
        options["final_init"] = None if args.final_init == "fan-in" else 3e-3
    if args.mirror_loss is not None:
        options["mirror_loss"] = args.mirror_loss
    if args.mirror_loss_start is not None:
        options["mirror_loss_start"] = args.mirror_loss_start
    if args.noise is not None:
        options["gaussian_sigma"] = args.noise
    return default_learner(robot, args.td3, **options)


def _widths(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise ValueError(
            f"--net takes comma-separated layer widths such as 400,300, got {text!r}"
        ) from None


def _param(text: str) -> tuple[str, Any]:
    """NAME=VALUE, the value a Python literal (a number, True) or else the text itself."""
    import ast

    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name, ast.literal_eval(value)
    except (ValueError, SyntaxError):
        return name, value


def _add_best(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--best",
        action="store_true",
        help="the run's best policy (best_policy.pt: in the gait band, then the highest success "
        "rate, gait-band criteria met and median distance, of the training's evaluations, the "
        "top 5 of them evaluated again from 20 starts when training ends), not its final one",
    )


def _evaluate(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.learning.evaluation import evaluate_run, evaluate_seeds
    from rl.learning.run_dir import RunDir

    options = {"episodes": args.episodes, "seed": args.seed, "best": args.best, "push": args.push}
    if (args.run_dir / RunDir.CONFIG).exists():
        return evaluate_run(args.run_dir, **options)
    return evaluate_seeds(
        args.run_dir, **options, progress=lambda message: print(message, file=sys.stderr)
    )


_EPISODE_COLUMNS = (
    ("fell", "fell", "{}"),
    ("distance", "m", "{:.2f}"),
    ("speed", "m/s", "{:.2f}"),
    ("cadence", "steps/s", "{:.2f}"),
    ("step_length", "step m", "{:.3f}"),
    ("step_length_ratio", "/leg", "{:.2f}"),
    ("symmetry_index_length", "SI len", "{:.2f}"),
    ("symmetry_index_time", "SI time", "{:.2f}"),
    ("double_support", "DS", "{:.2f}"),
    ("flight", "flight", "{:.2f}"),
    ("interlimb_phase", "phase", "{:.2f}"),
    ("cost_of_transport", "CoT", "{:.2f}"),
)
_3D_COLUMNS = (
    ("step_width", "width m", "{:.3f}"),
    ("symmetry_index_lateral", "SI lat", "{:.2f}"),
    ("heading_drift", "yaw rad", "{:.2f}"),
    ("upright", "upright", "{:.2f}"),
)


def _evaluation_columns(robot: str) -> tuple[tuple[str, str, str], ...]:
    """The episode columns, with the lateral figures for a robot whose band judges them (3D)."""
    from rl.profiles import profile

    band = profile(robot).gait_band
    return _EPISODE_COLUMNS + (_3D_COLUMNS if band and band.step_width is not None else ())


def _render_evaluation(result: dict[str, Any]) -> str:
    """Every episode as a row, then the medians and the gait band's verdict; for a folder of
    seeds, `_render_seed_evaluation`."""
    if "seeds" in result:
        return _render_seed_evaluation(result)
    episodes = result["per_episode"]
    columns = _evaluation_columns(result["robot"])
    header = ["#", *(label for _, label, _ in columns)]
    rows = [header]
    for k, episode in enumerate(episodes):
        rows.append([str(k), *(f.format(episode[key]) for key, _, f in columns)])
    rows.append(["med", "", *(f.format(result[key]) for key, _, f in columns if key != "fell")])
    widths = [max(len(row[i]) for row in rows) for i in range(len(header))]
    lines = [
        f"{result['run']} ({result['policy']}), {result['episodes']} perturbed starts"
        + (f", push {result['push']:g} N s" if result["push"] else ""),
        *("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows),
        f"falls {result['falls']} of {result['episodes']}; success rate "
        f"{result['success_rate']:.0%}; Froude {result['froude']:.3f}; step-period CV "
        f"{result['step_period_cv']:.2f}",
    ]
    if result["reward_rates"]:
        rates = ", ".join(f"{name} {rate:+.2f}" for name, rate in result["reward_rates"].items())
        lines.append(f"reward per second (median): {rates}")
    if "in_band" in result:
        verdict = "in the gait band" if result["in_band"] else "outside the gait band: fails "
        lines.append(verdict + ", ".join(result["failed"]))
    return "\n".join(lines)


def _render_seed_evaluation(result: dict[str, Any]) -> str:
    """A row of medians per seed, then their median, interquartile range and bootstrap
    interval, and the band's verdict counted over the seeds."""
    columns = (
        ("success_rate", "success", "{:.0%}"),
        ("falls", "falls", "{:.0f}"),
        *(c for c in _evaluation_columns(result["robot"]) if c[0] != "fell"),
    )
    across = result["across_seeds"]
    rows = [["seed", *(label for _, label, _ in columns), "band"]]
    for seed, run in result["seeds"].items():
        verdict = "in" if run.get("in_band") else f"fails {len(run.get('failed', ()))}"
        if run["policy"] != result["policy"]:
            seed += f" ({run['policy']})"
        rows.append([seed, *(f.format(run[key]) for key, _, f in columns), verdict])
    for name, keys in (
        ("median", ("median",)),
        ("IQR", ("q25", "q75")),
        ("95% CI", ("ci_low", "ci_high")),
    ):
        cells = ("-".join(f.format(across[key][k]) for k in keys) for key, _, f in columns)
        rows.append([name, *cells, ""])
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    seeds = len(result["seeds"])
    lines = [
        f"{result['run']}: {seeds} seeds ({result['policy']}), {result['episodes']} perturbed "
        "starts each" + (f", push {result['push']:g} N s" if result["push"] else ""),
        *("  ".join(c.rjust(w) for c, w in zip(row, widths, strict=True)) for row in rows),
        f"in the gait band: {result['in_band']} of {seeds} seeds",
    ]
    if result["failed"]:
        counts = ", ".join(f"{name} {n}" for name, n in result["failed"].items())
        lines.append(f"seeds failing each criterion: {counts}")
    return "\n".join(lines)


def _experiment(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.learning.experiment import run_experiment

    base = _learner_config(args, robot=args.robot, steps=args.steps, eval_every=args.eval_every)
    return run_experiment(
        base,
        args.seeds,
        args.out,
        models=tuple(args.models.split(",")),
        backend=args.backend,
        workers=args.workers,
        address=args.address,
        threshold=args.threshold,
        progress=lambda message: print(message, file=sys.stderr),
        overwrite=args.overwrite,
        batch=args.batch,
        resume=args.resume,
    )


def _render_experiment(result: dict[str, Any]) -> str:
    table = (Path(result["figure"]).parent / "table.md").read_text()
    return f"{table}\nfigure: {result['figure']}"


def _bench_train(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.bench_train import benchmark_training
    from rl.profiles import profile

    return {
        "robot": args.robot,
        **benchmark_training(
            profile(args.robot).env_id, hidden=_widths(args.net), steps=args.steps, seeds=args.seeds
        ),
    }


def _bench_learn(args: argparse.Namespace) -> dict[str, Any]:
    import sys

    from rl.faces.bench_learn import benchmark_learning

    config = _learner_config(
        args,
        robot=args.robot,
        reward=args.reward,
        parent=args.parent,
        steps=args.steps,
    )
    return benchmark_learning(
        config, args.seeds, progress=lambda message: print(message, file=sys.stderr)
    )


def _demo(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.demo import run_demo

    return run_demo(args.out, steps=args.steps, seed=args.seed)


def _render_demo(result: dict[str, Any]) -> str:
    from rl.faces.demo import render_demo

    return render_demo(result)


def _view(args: argparse.Namespace) -> dict[str, Any]:
    replay, source = _replay(args)
    result: dict[str, Any] = {
        "source": source,
        "frames": len(replay.qpos),
        "duration": float(replay.times[-1]),
        "assisted": replay.forces is not None,
    }
    if args.html:
        from rl.faces.viewer import write_html

        result["html"] = str(write_html(replay, args.html))
    if args.video:
        from rl.faces.video import frame_count, write_video

        fps, (width, height) = args.fps or 25.0, _size(args.size or "640x480")
        result["video"] = str(write_video(replay, args.video, fps, width, height, args.camera))
        result["video_frames"] = frame_count(replay, fps)
    if args.filmstrip:
        from rl.faces.video import write_filmstrip

        interval, size = 1.0 / (args.fps or 10.0), _size(args.size or "240x320")
        strip = write_filmstrip(
            replay, args.filmstrip, args.start, interval, args.frames, *size, args.camera
        )
        result["filmstrip"] = str(strip)
    if not (args.html or args.video or args.filmstrip):
        from rl.faces.viewer import serve

        result["url"] = serve(replay, wait=not args.no_wait)
    return result


def _replay(args: argparse.Namespace):
    """The replay `view` shows and what it is of."""
    if (args.run_dir is None) == (args.robot is None):
        raise ValueError("view takes either a run folder or --robot NAME")
    if args.robot is None:
        from rl.faces.replay import run_replay

        return run_replay(args.run_dir, args.seed, args.assistance, args.best), str(args.run_dir)
    from rl.faces.replay import load_trajectory, pose_replay
    from robots.registry import get_robot

    robot = get_robot(args.robot)
    description = robot.description()
    if args.trajectory is None:
        return pose_replay(description, robot.standing_configuration(description), args.dt), (
            f"{args.robot} standing"
        )
    trajectory = load_trajectory(args.trajectory)
    return pose_replay(description, trajectory, args.dt), str(args.trajectory)


def _pair(text: str) -> tuple[float, float]:
    """BALANCE,PROPULSION: the strength x of the parent's help."""
    try:
        balance, propulsion = (float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected balance,propulsion such as 1,0.5, got {text!r}"
        ) from None
    return balance, propulsion


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--size takes WIDTHxHEIGHT such as 640x480, got {text!r}") from None
    return width, height


def _figures(args: argparse.Namespace) -> dict[str, Any]:
    from rl.faces.figures import write_run_figures

    return write_run_figures(args.run_dir, args.out, seed=args.seed, best=args.best)
