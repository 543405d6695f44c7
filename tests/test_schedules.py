"""Assistance schedules: the decays' exact zeros, the learner-centred curriculum against a
synthetic learner with known structure, logs, checkpoints and parameter checks."""

import json
import math

import numpy as np
import pytest

from controllers.curriculum import CurriculumParams, line_search, search_directions
from controllers.schedules import (
    SCHEDULES,
    ConstantSchedule,
    ExponentialSchedule,
    LearnerCentredCurriculum,
    LinearSchedule,
    Schedule,
    make_schedule,
)

X0 = np.array([2000.0, 1000.0])
R_REF = 100.0
STEPS_PER_ITERATION = 2500
PARAMS = CurriculumParams()


class Learner:
    """A policy whose return is a known function of the assistance x and of training.

    Its skill k = rate * iterations (at most 1) sets the help it needs: x0 (1 - k) of balance and
    x0 (1 - 2k) of propulsion (learnt twice as fast), never below 0. Help beyond the need is
    worth nothing; each unit of shortfall, relative to |x0|, costs 4 R_ref. So lowering x below
    the need costs return, and training recovers it; at x = 0 the return reaches R_ref only once
    k = 1.
    """

    def __init__(self, rate: float = 0.01) -> None:
        self.rate = rate
        self.iterations = 0

    def train(self) -> None:
        self.iterations += 1

    def mean_return(self, x: np.ndarray) -> float:
        k = min(1.0, self.rate * self.iterations)
        need = X0 * np.clip([1.0 - k, 1.0 - 2.0 * k], 0.0, 1.0)
        shortfall = np.linalg.norm(np.maximum(need - x, 0.0)) / np.linalg.norm(X0)
        return R_REF * (1.0 - 4.0 * shortfall)


def run(schedule, learner, iterations, use_average=True):
    """Train and update `iterations` times (or until done); per iteration: (x before, average
    return, x after)."""
    history = []
    for _ in range(iterations):
        if schedule.done:
            break
        learner.train()
        before = schedule.x
        average = learner.mean_return(before)
        step = learner.iterations * STEPS_PER_ITERATION
        schedule.update(step, learner.mean_return, average if use_average else None)
        history.append((before, average, schedule.x))
    return history


def resume(schedule):
    """A twin of `schedule` loaded from its state after a round trip through JSON."""
    state = json.loads(json.dumps(schedule.state_dict()))
    twin = make_schedule(state["name"], state["x0"], **state["params"])
    twin.load_state_dict(state)
    return twin


@pytest.fixture(scope="module")
def full_run():
    """The default curriculum from x0 with R_ref given, run to the end."""
    schedule = LearnerCentredCurriculum(X0, reference_return=R_REF)
    history = run(schedule, Learner(), 1000)
    return schedule, history


# ---------------------------------------------------------------------------------- decays


@pytest.mark.parametrize(
    ("name", "params", "zero_step"),
    [("linear", {"decay_steps": 10_000}, 10_000), ("exponential", {"half_life": 1000.0}, 6644)],
)
def test_decays_reach_exactly_zero_at_the_stated_step(name, params, zero_step):
    schedule = make_schedule(name, X0, **params)
    assert schedule.zero_step == zero_step
    for step in (zero_step - 1, zero_step, zero_step + 1):
        fresh = make_schedule(name, X0, **params)
        x = fresh.update(step)
        assert fresh.final_phase == (step >= zero_step) == (x == 0).all(), step
    changes = []
    for step in range(0, zero_step + 200, 64):
        before = schedule.x
        if not np.array_equal(schedule.update(step), before):
            changes.append((step, tuple(schedule.x)))
    assert schedule.final_phase and not schedule.done
    assert [(r.step, r.x) for r in schedule.log] == changes
    assert changes[-1] == (math.ceil(zero_step / 64) * 64, (0.0, 0.0))
    assert len(changes) == math.ceil(zero_step / 64)  # every sample until 0 changed x


def test_linear_and_exponential_values():
    assert np.array_equal(LinearSchedule(X0, decay_steps=10_000).update(2500), 0.75 * X0)
    exponential = ExponentialSchedule(X0, half_life=1000.0, floor=0.01)
    assert np.array_equal(exponential.update(1000), X0 / 2)
    assert np.allclose(exponential.update(6643), X0 * 2 ** (-6.643))
    assert np.all(exponential.x > 0.01 * X0)  # just above the floor, one step before 0
    assert exponential.zero_step == math.ceil(1000 * math.log2(100))


def test_constant_never_changes():
    schedule = ConstantSchedule(X0)
    for step in range(0, 10_000, 1000):
        assert np.array_equal(schedule.update(step), X0)
    assert schedule.log == [] and not schedule.final_phase and not schedule.done
    assert ConstantSchedule([0.0, 0.0]).final_phase


def test_x_is_a_copy():
    schedule = ConstantSchedule(X0)
    schedule.x[0] = -1.0
    schedule.update(0)[1] = -1.0
    assert np.array_equal(schedule.x, X0)


# ------------------------------------------------------------------------------ curriculum


def test_search_directions_are_yus_five_and_generalise():
    x = np.array([3.0, 4.0])
    inward = -x / 5.0
    expected = [
        [-1.0, 0.0],
        [0.0, -1.0],
        inward,
        *((inward - e) / np.linalg.norm(inward - e) for e in np.eye(2)),
    ]
    assert np.allclose(search_directions(x), expected, rtol=0, atol=1e-15)
    assert len(search_directions(np.array([1.0, 2.0, 3.0]))) == 7
    assert np.array_equal(search_directions(np.array([5.0])), [[-1.0]])
    on_axis = search_directions(np.array([2.0, 0.0]))
    assert len(on_axis) == 3
    for directions in (on_axis, search_directions(np.array([1.0, 2.0, 3.0]))):
        assert np.allclose(np.linalg.norm(directions, axis=1), 1.0)


def test_line_search_bisects_into_yus_band():
    x, direction = np.array([10.0, 0.0]), np.array([-1.0, 0.0])

    def evaluate(point):
        return 100.0 - 50.0 * (10.0 - point[0])  # 100 - 50 alpha

    # Largest step 1 (0.1 |x|) earns 50 < 60: halve to 0.5 (75: passes, above 66, so go up),
    # then 0.75 (62.5: inside [60, 66]) ends it.
    point, trials = line_search(x, direction, evaluate, 60.0, 66.0, PARAMS)
    assert [t.step for t in trials] == [1.0, 0.5, 0.75]
    assert [t.accepted for t in trials] == [False, True, True]
    assert np.array_equal(point, [9.25, 0.0])
    # Without the band's upper bound the first success ends it: the step only halves.
    point, trials = line_search(x, direction, evaluate, 60.0, None, PARAMS)
    assert [t.step for t in trials] == [1.0, 0.5] and np.array_equal(point, [9.5, 0.0])
    # Success at the largest step is taken, even above the band; total failure keeps x.
    point, trials = line_search(x, direction, lambda p: 100.0, 60.0, 66.0, PARAMS)
    assert len(trials) == 1 and np.array_equal(point, [9.0, 0.0])
    point, trials = line_search(x, direction, lambda p: 0.0, 60.0, 66.0, PARAMS)
    assert len(trials) == 1 + PARAMS.max_halvings and point is x
    # A step never takes a component below 0, and a zero component is not searched along.
    point, trials = line_search(
        np.array([0.5, 9.0]), direction, lambda p: 100.0, 60.0, 66.0, PARAMS
    )
    assert np.array_equal(point, [0.0, 9.0])
    assert (
        line_search(np.array([0.0, 9.0]), direction, lambda p: 100.0, 60.0, 66.0, PARAMS)[1] == []
    )


def test_curriculum_reaches_zero_and_finishes(full_run):
    schedule, history = full_run
    assert schedule.done and schedule.final_phase and schedule.reached_reference
    assert np.array_equal(schedule.x, [0.0, 0.0])
    assert len(history) < 300  # skill is complete after 100 iterations; then 0.9 |x| per stage
    final = [i for i, (before, _, _) in enumerate(history) if not before.any()]
    assert final and history[final[-1]][1] >= R_REF  # the final phase ended at 100 % of R_ref,
    assert all(history[i][1] < R_REF for i in final[:-1])  # as soon as it got there
    assert len(final) == final[-1] - final[0] + 1  # and once at 0, x stayed there


def test_curriculum_moves_only_at_the_advance_threshold(full_run):
    _, history = full_run
    moved = [average for before, average, after in history if not np.array_equal(before, after)]
    waited = [average for before, average, after in history if np.array_equal(before, after)]
    assert len(moved) > 50 and len(waited) > 10  # it had to wait for the learner to recover
    assert min(moved) >= PARAMS.advance_threshold * R_REF
    assert any(average < PARAMS.advance_threshold * R_REF for average in waited)
    for before, average, after in history:
        if before.any() and average < PARAMS.advance_threshold * R_REF:
            assert np.array_equal(before, after)
        assert np.all(after <= before)  # assistance never grows


def test_curriculum_never_moves_below_the_retain_threshold(full_run):
    schedule, _ = full_run
    retain = PARAMS.retain_threshold * R_REF
    tolerance = PARAMS.zero_tolerance * np.linalg.norm(X0)
    previous = X0
    for record in schedule.log:
        assert record.trials, "every search evaluates"
        for trial in record.trials:
            assert trial.accepted == (trial.mean_return >= retain)
            assert min(trial.x) >= 0.0
        x = np.array(record.x)
        if not np.array_equal(x, previous):
            # x is an accepted trial point, up to zeroed crumbs (or 0 once |x| < epsilon).
            candidates = [np.array(t.x) for t in record.trials if t.accepted]
            assert any(
                np.all(np.abs(c - x) <= tolerance)
                or (not x.any() and np.linalg.norm(c) < PARAMS.epsilon * np.linalg.norm(X0))
                for c in candidates
            )
        previous = x
    assert any(not t.accepted for r in schedule.log for t in r.trials)  # the threshold did bite
    assert any(  # and so did the band: searches stopped inside it
        retain <= t.mean_return <= PARAMS.retain_band * retain
        for r in schedule.log
        for t in r.trials
    )


def test_curriculum_logs_every_change(full_run):
    schedule, history = full_run
    changes = [
        ((i + 1) * STEPS_PER_ITERATION, tuple(after))
        for i, (before, _, after) in enumerate(history)
        if not np.array_equal(before, after)
    ]
    logged = [(r.step, r.x) for r in schedule.log]
    assert changes == logged
    assert [r.average_return for r in schedule.log] == [
        average for before, average, after in history if not np.array_equal(before, after)
    ]


def test_curriculum_measures_what_it_is_not_given():
    """R_ref from evaluate(x0) at the first update, and the average return from evaluate(x)."""
    schedule = LearnerCentredCurriculum(X0)
    assert schedule.reference_return is None
    learner = Learner()
    calls = []

    def evaluate(x):
        calls.append(x)
        return learner.mean_return(x)

    learner.train()
    schedule.update(STEPS_PER_ITERATION, evaluate)
    assert schedule.reference_return == R_REF
    assert all(np.array_equal(x, X0) for x in calls[:3])  # 2 for R_ref, 1 for the average
    measured = run(schedule, learner, 1000, use_average=False)
    assert schedule.done and schedule.reached_reference
    given = LearnerCentredCurriculum(X0, reference_return=R_REF)
    reference = Learner()
    reference.train()
    given.update(STEPS_PER_ITERATION, reference.mean_return, reference.mean_return(X0))
    expected = run(given, reference, 1000)
    assert [r.x for r in schedule.log] == [r.x for r in given.log]
    assert len(measured) == len(expected)


def test_curriculum_searches_at_the_iteration_cap():
    """A learner that never improves, with R_ref above its return: each search waits for the
    cap; the first moves x only as far as the retain threshold allows, the second cannot move."""
    params = CurriculumParams(max_stage_iterations=3)
    reference = 150.0  # advance level 120 > the learner's 100; retain level 90
    schedule = LearnerCentredCurriculum(X0, params, reference_return=reference)
    learner = Learner(rate=0.0)
    history = run(schedule, learner, 6)
    moved = [i for i, (before, _, after) in enumerate(history) if not np.array_equal(before, after)]
    assert moved == [2]
    first, second = schedule.log
    assert (first.step, second.step) == (3 * STEPS_PER_ITERATION, 6 * STEPS_PER_ITERATION)
    for record in schedule.log:
        assert record.average_return < params.advance_threshold * reference
    assert learner.mean_return(np.array(first.x)) >= params.retain_threshold * reference
    assert second.x == first.x and not any(t.accepted for t in second.trials)


@pytest.mark.parametrize(("cap", "iterations", "reached"), [(4, 5, False), (200, 100, True)])
def test_final_phase_ends_at_the_reference_or_the_cap(cap, iterations, reached):
    """epsilon = 0.95 ends the withdrawal at the first search (|x| = 0.9 |x0|); at x = 0 the
    learner earns R_ref once its skill is complete, after 100 iterations."""
    params = CurriculumParams(max_stage_iterations=cap, epsilon=0.95)
    schedule = LearnerCentredCurriculum(X0, params, reference_return=R_REF)
    history = run(schedule, Learner(), 1000)
    assert [r.x for r in schedule.log] == [(0.0, 0.0)]
    assert schedule.done and schedule.final_phase and schedule.reached_reference == reached
    assert len(history) == iterations
    assert schedule.update(10**9, lambda x: 0.0, 0.0).tolist() == [0.0, 0.0]  # done: x stays 0


@pytest.mark.parametrize("split", [1, 37, 120])
def test_resumed_curriculum_continues_exactly(full_run, split):
    uninterrupted, history = full_run
    schedule = LearnerCentredCurriculum(X0, reference_return=R_REF)
    learner = Learner()
    first = run(schedule, learner, split)
    twin = resume(schedule)
    assert twin.state_dict() == schedule.state_dict()
    second = run(twin, learner, 1000)
    xs = [after for _, _, after in first + second]
    assert len(xs) == len(history)
    assert all(np.array_equal(a, b) for a, (_, _, b) in zip(xs, history, strict=True))
    assert twin.log == uninterrupted.log
    assert twin.state_dict() == uninterrupted.state_dict()


@pytest.mark.parametrize(
    "schedule",
    [LinearSchedule(X0, decay_steps=9000), ExponentialSchedule(X0, half_life=800.0)],
)
def test_resumed_decay_continues_exactly(schedule):
    uninterrupted = make_schedule(schedule.name, X0, **schedule.params)
    expected = [uninterrupted.update(step) for step in range(0, 12_000, 300)]
    got = [schedule.update(step) for step in range(0, 4800, 300)]
    schedule = resume(schedule)
    got += [schedule.update(step) for step in range(4800, 12_000, 300)]
    assert all(np.array_equal(a, b) for a, b in zip(got, expected, strict=True))
    assert schedule.state_dict() == uninterrupted.state_dict()


def test_state_of_another_schedule_is_refused():
    state = LinearSchedule(X0, decay_steps=100).state_dict()
    with pytest.raises(ValueError, match="decay_steps"):
        LinearSchedule(X0, decay_steps=200).load_state_dict(state)
    with pytest.raises(ValueError, match="'linear'"):
        ConstantSchedule(X0).load_state_dict(state)
    curriculum = LearnerCentredCurriculum(X0, reference_return=R_REF).state_dict()
    with pytest.raises(ValueError, match="retain_threshold"):
        LearnerCentredCurriculum(
            X0, CurriculumParams(retain_threshold=0.5), reference_return=R_REF
        ).load_state_dict(curriculum)


# ------------------------------------------------------------------------- factory, errors


def test_make_schedule_builds_every_schedule():
    assert set(SCHEDULES) == {"constant", "linear", "exponential", "curriculum"}
    built = [
        make_schedule("constant", X0),
        make_schedule("linear", X0, decay_steps=10),
        make_schedule("exponential", X0, half_life=5.0, floor=0.1),
        make_schedule("curriculum", X0, advance_threshold=0.9, reference_return=R_REF),
    ]
    for schedule in built:
        assert isinstance(schedule, Schedule) and schedule.name in SCHEDULES
        assert json.loads(json.dumps(schedule.state_dict())) == schedule.state_dict()
    assert built[3].params["advance_threshold"] == 0.9
    with pytest.raises(ValueError, match="unknown schedule 'cosine'; choose one of constant"):
        make_schedule("cosine", X0)
    with pytest.raises(ValueError, match="'linear' has no parameter half_life; it takes decay_"):
        make_schedule("linear", X0, half_life=5.0)
    with pytest.raises(ValueError, match="'constant' has no parameter floor; it takes none"):
        make_schedule("constant", X0, floor=0.1)
    with pytest.raises(ValueError, match=r"retain_threshold must be a finite number, got '0\.5'"):
        make_schedule("curriculum", X0, retain_threshold="0.5")


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: ConstantSchedule([-1.0, 2.0]), "non-negative"),
        (lambda: ConstantSchedule([]), "non-empty"),
        (lambda: ConstantSchedule([[1.0, 2.0]]), "vector"),
        (lambda: ConstantSchedule([math.nan, 1.0]), "finite"),
        (lambda: LearnerCentredCurriculum([0.0, 0.0]), "x0 is 0"),
        (lambda: LearnerCentredCurriculum(X0, reference_return=-5.0), "positive return"),
        (lambda: CurriculumParams(retain_threshold=0.9), "0 < retain_threshold < advance"),
        (lambda: CurriculumParams(advance_threshold=1.2), "advance_threshold <= final"),
        (lambda: CurriculumParams(retain_threshold=0.0), "0 < retain_threshold"),
        (lambda: CurriculumParams(epsilon=0.0), "epsilon must be > 0"),
        (lambda: CurriculumParams(epsilon=-1e-3), "epsilon must be > 0"),
        (lambda: CurriculumParams(retain_band=1.0), "retain_band"),
        (lambda: CurriculumParams(max_step_fraction=0.0), "max_step_fraction"),
        (lambda: CurriculumParams(max_halvings=-1), "max_halvings must be an integer >= 0"),
        (lambda: CurriculumParams(max_stage_iterations=0), "max_stage_iterations"),
        (lambda: LinearSchedule(X0, decay_steps=0), "decay_steps"),
        (lambda: ExponentialSchedule(X0, half_life=-1.0), "half_life"),
        (lambda: ExponentialSchedule(X0, half_life=10.0, floor=1.0), "floor"),
    ],
)
def test_bad_parameters_raise(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_curriculum_waits_until_the_policy_succeeds_with_help():
    """A reference return <= 0 means the policy fails even at x0: x stays, R_ref is measured
    again at the next update."""
    schedule = LearnerCentredCurriculum(X0)
    returns = iter([-5.0, -5.0, 0.0, 0.0, R_REF, R_REF])
    for step in (1, 2):
        assert np.array_equal(schedule.update(step, lambda x: next(returns), 0.0), X0)
        assert schedule.reference_return is None and schedule.log == []
    schedule.update(3, lambda x: next(returns), 0.0)
    assert schedule.reference_return == R_REF


def test_bad_updates_raise():
    schedule = LearnerCentredCurriculum(X0)
    with pytest.raises(ValueError, match="needs evaluate"):
        schedule.update(0, average_return=1.0)
    with pytest.raises(ValueError, match="evaluate returned nan"):
        schedule.update(0, lambda x: math.nan)
    given = LearnerCentredCurriculum(X0, reference_return=R_REF)
    with pytest.raises(ValueError, match="average_return must be finite"):
        given.update(0, lambda x: R_REF, math.inf)
    decay = LinearSchedule(X0, decay_steps=10)
    decay.update(5)
    with pytest.raises(ValueError, match="not decrease"):
        decay.update(4)
