"""Analytic validation of the walking automaton against the walker's own dynamics.

Three questions, each answered with a counterexample where the answer is "no":

1. Flow: for every pair of orthants that share a face x_i = 0, can the single-support flow cross
   from one into the other? On a face theta_i = 0 the normal rate is dtheta_i, whose sign the
   orthants fix; on a face dtheta_i = 0 it is theta_i'', whose extremes over the face (within
   stated state bounds) are found with CasADi and IPOPT from several starts.
2. Reset: which orthants can heel strike send O4 to? The post-impact rates are linear in the
   pre-impact rates, so their signs over O4 follow from a scan of the impact geometry.
3. Orbit: does a given orbit (by default the passive limit cycle) stay in Q, move only along E
   and reset into the automaton's reset target?
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from toolbox.automaton import Automaton, face_neighbours, orthant, orthant_codes
from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate_step
from toolbox.limit_cycle import LimitCycle, find_limit_cycle

__all__ = [
    "StateBounds",
    "Transition",
    "Validation",
    "derive_automaton",
    "describe_validation",
    "validate_automaton",
]

COORDINATES = ("theta1", "theta2", "dtheta1", "dtheta2")
RATE_TOLERANCE = 1e-9


@dataclass(frozen=True)
class StateBounds:
    """The box the flow question is asked in: |theta_i| <= angle, |dtheta_i| <= rate."""

    angle: float = 0.6
    rate: float = 3.0

    def box(self, pattern: str, face: int) -> tuple[np.ndarray, np.ndarray]:
        """Bounds of the face x_face = 0 of the closed orthant `pattern`."""
        limits = np.array([self.angle, self.angle, self.rate, self.rate])
        low = np.where(np.array(list(pattern)) == "+", 0.0, -limits)
        high = np.where(np.array(list(pattern)) == "+", limits, 0.0)
        low[face] = high[face] = 0.0
        return low, high


@dataclass(frozen=True)
class Transition:
    """Whether the flow can carry a state from orthant `source` into `target` across a face."""

    source: str
    target: str
    face: int
    possible: bool
    rate: float
    """The extreme normal rate found on the face, signed towards `target` (> 0: crosses)."""
    state: np.ndarray
    """Where that extreme is reached: the counterexample when the edge is outside E."""
    in_e: bool

    def summary(self, automaton: Automaton) -> dict[str, Any]:
        entry: dict[str, Any] = {
            "from": _name(automaton, self.source),
            "to": _name(automaton, self.target),
            "face": f"{COORDINATES[self.face]} = 0",
            "possible": self.possible,
            "in_E": self.in_e,
        }
        if self.possible and not self.in_e:
            entry["counterexample"] = {
                "state": self.state.tolist(),
                "condition": (
                    f"at {COORDINATES[self.face]} = 0 the flow moves "
                    f"{COORDINATES[self.face]} towards {entry['to']} "
                    f"at {self.rate:.4g} per s; E has no edge {entry['from']} -> {entry['to']}"
                ),
            }
        return entry


@dataclass
class Validation:
    """The answers to the three questions for one automaton and one walker."""

    automaton: Automaton
    bounds: StateBounds
    transitions: list[Transition]
    reset_targets: dict[str, np.ndarray]
    """Orthant reachable by heel strike from O4 -> a pre-impact state that reaches it."""
    cycle: LimitCycle
    orbit_orthants: list[str]
    violations: list[dict[str, Any]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        post = orthant(self.cycle.fixed_point)
        reset_target = self.automaton.Q[self.automaton.reset[1]]
        return {
            "automaton": self.automaton.name,
            "bounds": {"angle": self.bounds.angle, "rate": self.bounds.rate},
            "orbit_orthants": self.orbit_orthants,
            "reset": {
                "orthant": _name(self.automaton, post),
                "is_O1": post == self.automaton.Q["O1"],
                "is_reset_target": post == reset_target,
                "reachable_from_O4": [_name(self.automaton, p) for p in self.reset_targets],
            },
            "transitions": [t.summary(self.automaton) for t in self.transitions],
            "possible_edges_outside_E": sum(t.possible and not t.in_e for t in self.transitions),
            "violations": self.violations,
        }


def describe_validation(summary: dict[str, Any]) -> list[str]:
    """The verdict of `Validation.summary` as text lines: the violations (or that there are
    none) first, then the orbit's orthants and where heel strike sends O4."""
    violations = summary["violations"]
    verdict = (
        f"{len(violations)} violation{'s' * (len(violations) != 1)}"
        if violations
        else "no violations: the limit cycle follows this automaton"
    )
    reset = summary["reset"]
    target = "the automaton's reset target" if reset["is_reset_target"] else "not its target"
    return [
        f"Automaton '{summary['automaton']}': {verdict}",
        *(f"  violation: {v['message']}" for v in violations),
        f"  orbit visits {' -> '.join(summary['orbit_orthants'])}",
        f"  heel strike sends O4 to {reset['orthant']} ({target})",
    ]


def _name(automaton: Automaton, pattern: str) -> str:
    return automaton.names_by_code[orthant_codes(_sign_state(pattern)[None])[0]]


def _sign_state(pattern: str) -> np.ndarray:
    return np.array([1.0 if s == "+" else -1.0 for s in pattern])


def validate_automaton(
    walker: CompassWalker,
    automaton: Automaton,
    controller: Callable[[ca.SX], ca.SX] | None = None,
    bounds: StateBounds | None = None,
    cycle: LimitCycle | None = None,
    starts: int = 6,
    seed: int = 0,
) -> Validation:
    """Check `automaton` against the flow, the reset map and the limit cycle of `walker`.

    Parameters
    ----------
    controller
        Generalised forces on (theta1, theta2) as a CasADi expression of the state, for the closed
        loop; None validates the passive walker.
    cycle
        The orbit to check; by default the limit cycle found from the walker (and controller).
    starts
        IPOPT starts per face and direction; more make a missed crossing less likely.
    """
    bounds = bounds or StateBounds()
    flow = walker.symbolic_flow(controller)
    numeric_controller = None
    if controller is not None:
        x = ca.SX.sym("x", 4)
        law = ca.Function("controller", [x], [controller(x)])
        numeric_controller = lambda _t, state: law(state).full().ravel()  # noqa: E731
    cycle = cycle or find_limit_cycle(walker, controller=numeric_controller)
    transitions = _flow_transitions(flow, automaton, bounds, starts, np.random.default_rng(seed))
    reset_targets = _reset_targets(walker, automaton, bounds)
    orbit_orthants, violations = _check_orbit(walker, automaton, cycle, numeric_controller)
    return Validation(
        automaton, bounds, transitions, reset_targets, cycle, orbit_orthants, violations
    )


def _flow_transitions(
    flow: ca.Function,
    automaton: Automaton,
    bounds: StateBounds,
    starts: int,
    rng: np.random.Generator,
) -> list[Transition]:
    x = ca.SX.sym("x", 4)
    dx = flow(x)
    solvers = {
        (face, sign): ca.nlpsol(
            f"extreme_{face}_{'up' if sign > 0 else 'down'}",
            "ipopt",
            {"x": x, "f": -sign * dx[face]},
            {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"},
        )
        for face in (2, 3)
        for sign in (-1, 1)
    }
    transitions = []
    for source, target in sorted(face_neighbours()):
        face = next(i for i in range(4) if source[i] != target[i])
        sign = 1.0 if target[face] == "+" else -1.0  # direction of travel across the face
        low, high = bounds.box(source, face)
        if face < 2:  # d(theta_i)/dt = dtheta_i, whose sign the orthants fix
            rate_index = face + 2
            state = (low + high) / 2
            state[rate_index] = high[rate_index] if sign > 0 else low[rate_index]
            rate = sign * state[rate_index]
        else:
            state, rate = _extreme(
                solvers[face, int(sign)], low, high, face, sign, flow, starts, rng
            )
        possible = bool(rate > RATE_TOLERANCE)
        transitions.append(
            Transition(
                source, target, face, possible, float(rate), state, automaton.allows(source, target)
            )
        )
    return transitions


def _extreme(
    solver: ca.Function,
    low: np.ndarray,
    high: np.ndarray,
    face: int,
    sign: float,
    flow: ca.Function,
    starts: int,
    rng: np.random.Generator,
) -> tuple[np.ndarray, float]:
    """The state of the face box where the normal rate, signed by `sign`, is largest."""
    guesses = [(low + high) / 2] + [rng.uniform(low, high) for _ in range(starts - 1)]
    best_state, best_rate = guesses[0], -np.inf
    for guess in guesses:
        solution = solver(x0=guess, lbx=low, ubx=high)
        state = np.clip(solution["x"].full().ravel(), low, high)
        rate = sign * float(flow(state)[face])
        if rate > best_rate:
            best_state, best_rate = state, rate
    return best_state, best_rate


def _reset_targets(
    walker: CompassWalker, automaton: Automaton, bounds: StateBounds, samples: int = 61
) -> dict[str, np.ndarray]:
    """Orthants heel strike can send O4 to, each with a pre-impact state that gets there.

    On the guard theta2 = -theta1 - 2 gamma, and the post-impact rates are linear in the
    pre-impact rates, so a scan of theta1 and of directions in the (dtheta1, dtheta2) <= 0
    quadrant finds every reachable sign pattern.
    """
    o4 = automaton.Q["O4"]
    upper = min(-walker.slope, bounds.angle - 2 * walker.slope)
    targets: dict[str, np.ndarray] = {}
    for th1, angle in itertools.product(
        np.linspace(-bounds.angle, upper, samples)[:-1], np.linspace(0.0, np.pi / 2, samples)
    ):
        rates = -bounds.rate * np.array([np.cos(angle), np.sin(angle)])
        pre = np.array([th1, -th1 - 2 * walker.slope, *rates])
        if orthant(pre) != o4:
            continue
        post = orthant(walker.impact(pre).post)
        targets.setdefault(post, pre)
    return targets


def _check_orbit(
    walker: CompassWalker,
    automaton: Automaton,
    cycle: LimitCycle,
    controller: Callable | None,
) -> tuple[list[str], list[dict[str, Any]]]:
    """The orthants one step of the cycle visits, and where it breaks the automaton."""
    _, states, _ = simulate_step(walker, cycle.fixed_point, controller=controller, max_step=1e-3)
    codes = orthant_codes(states)
    changes = np.concatenate(([0], np.flatnonzero(np.diff(codes)) + 1))
    names = automaton.names_by_code
    visited = [names[codes[i]] for i in changes]
    violations: list[dict[str, Any]] = []
    for start, name in zip(changes, visited, strict=True):
        if not automaton.in_q[codes[start]]:
            violations.append(
                {
                    "kind": "invariant",
                    "state": states[start].tolist(),
                    "message": f"the orbit enters {name}, outside Q, at "
                    f"{_format_state(states[start])}: "
                    f"{_broken_conditions(automaton, states[start])}",
                }
            )
    for (i, src), (j, dst) in itertools.pairwise(zip(changes, visited, strict=True)):
        if automaton.in_q[codes[i]] and automaton.in_q[codes[j]] and not automaton.allows(src, dst):
            violations.append(
                {
                    "kind": "edge",
                    "state": states[j].tolist(),
                    "message": f"the orbit moves {src} -> {dst}, which is not an edge of E",
                }
            )
    pre, post = orthant(cycle.pre_impact), orthant(cycle.fixed_point)
    reset = tuple(automaton.Q[s] for s in automaton.reset)
    if (pre, post) != reset:
        violations.append(
            {
                "kind": "reset",
                "state": cycle.fixed_point.tolist(),
                "message": f"heel strike sends {_name(automaton, pre)} to "
                f"{_name(automaton, post)} "
                f"({_format_state(cycle.fixed_point)}), not {automaton.reset[0]} -> "
                f"{automaton.reset[1]} as the automaton's reset says",
            }
        )
    return visited, violations


def _format_state(x: np.ndarray) -> str:
    return ", ".join(f"{c} = {v:+.4f}" for c, v in zip(COORDINATES, x, strict=True))


def _broken_conditions(automaton: Automaton, x: np.ndarray) -> str:
    """Which inequality of the nearest orthant of Q the state breaks."""
    pattern = orthant(x)
    nearest = min(
        automaton.Q.items(),
        key=lambda item: sum(a != b for a, b in zip(item[1], pattern, strict=True)),
    )
    broken = [
        f"{c} {'> 0' if want == '+' else '<= 0'} fails"
        for c, want, have in zip(COORDINATES, nearest[1], pattern, strict=True)
        if want != have
    ]
    return f"closest to {nearest[0]}, where {' and '.join(broken)}"


def derive_automaton(validation: Validation, name: str = "derived") -> Automaton:
    """The automaton the orbit actually follows: the checked one, plus every orthant the orbit
    visits outside Q (the first is named O0, then O0b, ...), the orbit's transitions, self-loops
    on the new states, and the orbit's own reset edge."""
    automaton = validation.automaton
    outside = [o for o in validation.orbit_orthants if o not in automaton.Q]
    labels = {
        pattern: "O0" + ("" if k == 0 else chr(ord("a") + k))
        for k, pattern in enumerate(dict.fromkeys(outside))
    }
    new_states = {label: pattern for pattern, label in labels.items()}
    renamed = [labels.get(o, o) for o in validation.orbit_orthants]
    edges = set(itertools.pairwise(renamed)) | {(s, s) for s in new_states}
    reset = (renamed[-1], renamed[0])
    return automaton.derive(
        name,
        states=new_states,
        edges=edges | {reset},
        reset=reset,
        description=f"derived by toolbox.validation from the orbit {' -> '.join(renamed)}",
    )
