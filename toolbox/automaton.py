"""The symbolic walking automaton (Harnack et al., CDC 2023): orthants of the compass walker's
state space as the discrete walking states Q, and the transitions E between them that make a step.

An orthant is the sign pattern of x = (theta1, theta2, dtheta1, dtheta2): "+" means > 0 and "-"
means <= 0, exactly as in the paper's invariants (6)-(9), so exact zeros (and -0.0) count as "-".
NaN compares false and so counts as "-" too. (Harnack's own code puts exact zeros outside Q; this
module follows the paper's inequalities.) A pattern is a 4-character string over
(theta1, theta2, dtheta1, dtheta2), e.g. "+--+"; internally it is a code 0..15 with theta1 as the
most significant bit, so that one 16 x 16 table indexed by codes answers every transition question
in constant time.

The edge O4 -> O1 is the heel-strike reset mu_3 (10): the legs swap roles, so it is crossed by the
swap and not by the continuous flow. An environment hands the automaton the post-swap state.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from itertools import product
from types import MappingProxyType

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "AUTOMATA",
    "DEFAULT_AUTOMATON",
    "PATTERNS",
    "Automaton",
    "face_neighbours",
    "get_automaton",
    "orthant",
    "orthant_code",
    "orthant_codes",
    "orthant_name",
    "orthant_pattern",
    "orthant_sequence",
    "pattern_code",
    "register_automaton",
]

PATTERNS: tuple[str, ...] = tuple("".join(signs) for signs in product("-+", repeat=4))
"""The 16 sign patterns, indexed by their code ("----" is 0, "++++" is 15)."""

_CODE_OF = {pattern: code for code, pattern in enumerate(PATTERNS)}
_BIT_WEIGHTS = np.array([8, 4, 2, 1])

DEFAULT_AUTOMATON = "harnack"
"""The variant used when none is named: Harnack's reward figure, with self-loops."""


def pattern_code(pattern: str) -> int:
    """The code 0..15 of a sign pattern such as "+--+"."""
    try:
        return _CODE_OF[pattern]
    except KeyError:
        raise ValueError(
            f"not a sign pattern: {pattern!r}; expected 4 characters of '+'/'-' over "
            "(theta1, theta2, dtheta1, dtheta2)"
        ) from None


def orthant_code(x: ArrayLike) -> int:
    """The orthant code 0..15 of one state; cheap enough for every env step.

    An array is turned into Python floats first: four comparisons of numpy scalars cost about
    15 times as much; conditional expressions cost a third of bool arithmetic.
    """
    theta1, theta2, dtheta1, dtheta2 = x.tolist() if isinstance(x, np.ndarray) else x
    return (
        (8 if theta1 > 0 else 0)
        + (4 if theta2 > 0 else 0)
        + (2 if dtheta1 > 0 else 0)
        + (1 if dtheta2 > 0 else 0)
    )


def orthant(x: ArrayLike) -> str:
    """The sign pattern of one state x = (theta1, theta2, dtheta1, dtheta2); zeros are "-"."""
    return PATTERNS[orthant_code(x)]


def orthant_codes(states: ArrayLike) -> NDArray[np.intp]:
    """The orthant codes of an N x 4 array of states, as an int array of length N."""
    states = np.asarray(states, dtype=float)
    if states.ndim != 2 or states.shape[1] != 4:
        raise ValueError(f"expected an N x 4 array of states, got shape {states.shape}")
    return ((states > 0) @ _BIT_WEIGHTS).astype(np.intp)


def face_neighbours() -> frozenset[tuple[str, str]]:
    """Ordered pairs (both directions) of sign patterns differing in exactly one coordinate.

    A continuous trajectory generically crosses one coordinate hyperplane at a time, so these 64
    pairs are the orthant changes the flow mu_1 can make; any other edge needs the reset mu_3.
    """
    return frozenset(
        (PATTERNS[code], PATTERNS[code ^ bit]) for code in range(16) for bit in (1, 2, 4, 8)
    )


@dataclass(frozen=True)
class Automaton:
    """The discrete part (Q, E) of the walking hybrid automaton H, plus its reset edge.

    `Q` maps state names to sign patterns; `E` holds directed edges between names in Q; `reset` is
    the edge of E taken through the leg swap mu_3. Construction precomputes, per code,
    `names_by_code` (the name of each of the 16 patterns, or the pattern itself outside Q),
    `in_q` (16 booleans) and `transition_table` (16 x 16 booleans, [previous, current]): True where
    the reward (12) is +1, i.e. an edge of E, or entering Q from outside.
    """

    name: str
    Q: Mapping[str, str]
    E: frozenset[tuple[str, str]]
    reset: tuple[str, str] = ("O4", "O1")
    description: str = ""
    names_by_code: tuple[str, ...] = field(init=False, repr=False, compare=False)
    in_q: NDArray[np.bool_] = field(init=False, repr=False, compare=False)
    transition_table: NDArray[np.bool_] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        states = dict(self.Q)
        edges = frozenset((src, dst) for src, dst in self.E)
        if not self.name:
            raise ValueError("an automaton needs a non-empty name")
        for state, pattern in states.items():
            if not state or state in _CODE_OF:
                raise ValueError(f"automaton {self.name!r}: bad state name {state!r}")
            pattern_code(pattern)
        if len(set(states.values())) != len(states):
            raise ValueError(f"automaton {self.name!r}: two states share a sign pattern")
        stray = sorted({s for edge in edges for s in edge} - set(states))
        if stray:
            raise ValueError(f"automaton {self.name!r}: edges use states not in Q: {stray}")
        if tuple(self.reset) not in edges:
            raise ValueError(f"automaton {self.name!r}: reset edge {self.reset} is not in E")

        names = list(PATTERNS)
        for state, pattern in states.items():
            names[_CODE_OF[pattern]] = state
        in_q = np.zeros(16, dtype=bool)
        in_q[[_CODE_OF[p] for p in states.values()]] = True
        table = np.outer(~in_q, in_q)  # entering Q from outside
        for src, dst in edges:
            table[_CODE_OF[states[src]], _CODE_OF[states[dst]]] = True
        in_q.setflags(write=False)
        table.setflags(write=False)

        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "Q", MappingProxyType(states))
        set_(self, "E", edges)
        set_(self, "reset", tuple(self.reset))
        set_(self, "names_by_code", tuple(names))
        set_(self, "in_q", in_q)
        set_(self, "transition_table", table)

    def __reduce__(self) -> tuple:
        """Pickle by the constructor's arguments (the precomputed tables are rebuilt), so that
        environments holding an automaton can be checkpointed."""
        return (Automaton, (self.name, dict(self.Q), self.E, self.reset, self.description))

    def __hash__(self) -> int:
        return hash((self.name, frozenset(self.Q.items()), self.E, self.reset, self.description))

    def code_of(self, orthant: str) -> int:
        """The code of a state name of Q or of a sign pattern."""
        if orthant in self.Q:
            return _CODE_OF[self.Q[orthant]]
        if orthant in _CODE_OF:
            return _CODE_OF[orthant]
        raise ValueError(
            f"unknown orthant {orthant!r} for automaton {self.name!r}: expected one of "
            f"{', '.join(self.Q)} or a sign pattern such as '+--+'"
        )

    def is_in_Q(self, orthant: str | ArrayLike) -> bool:
        """Whether a state name, a sign pattern or a state vector lies in Q."""
        code = self.code_of(orthant) if isinstance(orthant, str) else orthant_code(orthant)
        return bool(self.in_q[code])

    def allows(self, src: str, dst: str) -> bool:
        """Whether (src, dst) is an edge of E; names or sign patterns."""
        return (
            self.names_by_code[self.code_of(src)],
            self.names_by_code[self.code_of(dst)],
        ) in self.E

    def follows(self, src: str, dst: str) -> bool:
        """Whether the change src -> dst earns +1 in (12): an edge of E, or entering Q."""
        return bool(self.transition_table[self.code_of(src), self.code_of(dst)])

    def derive(
        self,
        name: str,
        *,
        states: Mapping[str, str] | None = None,
        edges: Iterable[tuple[str, str]] = (),
        drop_edges: Iterable[tuple[str, str]] = (),
        reset: tuple[str, str] | None = None,
        description: str = "",
    ) -> Automaton:
        """A new automaton with extra states and edges (e.g. a post-impact orthant O0).

        New state names must not already be in Q; `drop_edges` are removed after `edges` are
        added; `reset` defaults to this automaton's reset edge.
        """
        states = dict(states or {})
        clash = sorted(set(states) & set(self.Q))
        if clash:
            raise ValueError(f"states already in {self.name!r}: {clash}")
        return Automaton(
            name=name,
            Q={**self.Q, **states},
            E=(self.E | frozenset(edges)) - frozenset(drop_edges),
            reset=self.reset if reset is None else reset,
            description=description,
        )


_REGISTRY: dict[str, Automaton] = {}
AUTOMATA: Mapping[str, Automaton] = MappingProxyType(_REGISTRY)
"""Read-only view of the registered variants, by name."""


def register_automaton(automaton: Automaton, *, overwrite: bool = False) -> Automaton:
    """Make `automaton` available by name to `get_automaton` (and so as a reward variant).

    Registering an equal automaton again is a no-op; replacing a different one under the same name
    needs `overwrite=True`, so that a typo cannot silently change a variant in use.
    """
    existing = _REGISTRY.get(automaton.name)
    if existing is not None and existing != automaton and not overwrite:
        raise ValueError(
            f"automaton {automaton.name!r} is already registered with a different definition; "
            "pass overwrite=True to replace it"
        )
    _REGISTRY[automaton.name] = automaton
    return automaton


def get_automaton(variant: Automaton | str = DEFAULT_AUTOMATON) -> Automaton:
    """A registered automaton by name (an `Automaton` passes through unchanged)."""
    if isinstance(variant, Automaton):
        return variant
    try:
        return _REGISTRY[variant]
    except KeyError:
        raise ValueError(
            f"unknown automaton variant {variant!r}; choose from {', '.join(_REGISTRY)}"
        ) from None


def orthant_name(pattern: str, automaton: Automaton | str = DEFAULT_AUTOMATON) -> str:
    """The state name ("O1".."O4") of a sign pattern, or the pattern itself outside Q."""
    return get_automaton(automaton).names_by_code[pattern_code(pattern)]


def orthant_pattern(orthant: str, automaton: Automaton | str = DEFAULT_AUTOMATON) -> str:
    """The sign pattern of a state name of Q (a sign pattern is returned as it is)."""
    return PATTERNS[get_automaton(automaton).code_of(orthant)]


def orthant_sequence(
    states: ArrayLike, automaton: Automaton | str = DEFAULT_AUTOMATON
) -> list[str]:
    """The orthants an N x 4 trajectory visits, in order, with consecutive repeats collapsed."""
    codes = orthant_codes(states)
    if codes.size == 0:
        return []
    changes = np.flatnonzero(np.diff(codes)) + 1
    names = get_automaton(automaton).names_by_code
    return [names[code] for code in codes[np.concatenate(([0], changes))]]


_CYCLE = {"O1": "+--+", "O2": "++-+", "O3": "-+-+", "O4": "-+--"}
register_automaton(
    Automaton(
        name="paper",
        Q=_CYCLE,
        E=frozenset({("O1", "O2"), ("O2", "O3"), ("O3", "O4"), ("O4", "O1")}),
        description="E exactly as eq. (5): no self-loops, so dwelling in an orthant earns -1.",
    )
)
register_automaton(
    _REGISTRY["paper"].derive(
        "harnack",
        edges=((state, state) for state in _CYCLE),
        description="E with self-loops, as Harnack's reward figure: dwelling in Q earns +1.",
    )
)
register_automaton(
    _REGISTRY["harnack"].derive(
        "corrected",
        states={"O0": "+---"},
        edges={("O4", "O0"), ("O0", "O0"), ("O0", "O1")},
        reset=("O4", "O0"),
        description="The automaton the passive compass gait follows (toolbox.validation derives "
        "it): heel strike lands in O0 = +---, the new swing leg still moving backwards, and the "
        "flow then enters O1. O4 -> O1 stays, for resets with a forward-moving swing leg.",
    )
)
