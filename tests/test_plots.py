"""The orthant timeline (one row per orthant visited, Q's states first), the footfall
diagram (a bar per contact), the phase portrait's legend, and the training figures of a short
run (few points, drawn as markers)."""

import numpy as np
from matplotlib.figure import Figure

from rl.faces.figures import plot_assistance_schedule
from rl.learning.experiment import plot_learning_curves
from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate_step
from toolbox.limit_cycle import find_limit_cycle
from toolbox.plots import plot_footfalls, plot_orthant_timeline, plot_phase_portrait


def test_orthant_timeline_of_the_limit_cycle():
    walker = CompassWalker("goswami", slope=0.0525)
    t, states, _ = simulate_step(walker, find_limit_cycle(walker).fixed_point, max_step=0.01)
    fig = plot_orthant_timeline(np.asarray(t), states, automaton="harnack")
    labels = [tick.get_text() for tick in fig.axes[0].get_yticklabels()]
    assert labels == ["O1", "O2", "O3", "O4", "+---"]  # heel strike lands outside Q first


def test_footfall_diagram_draws_a_bar_per_contact():
    # a walk of 1-s strides: each foot down for 0.6 s, the right half a stride after the left
    times = np.arange(0.0, 3.0, 0.1)
    phase = times % 1.0
    left = phase < 0.6
    right = ((phase + 0.5) % 1.0) < 0.6
    contacts = np.column_stack((left, right))
    fig = plot_footfalls(times, contacts, np.zeros((len(times), 2)), title="walk")
    bars = [len(collection.get_paths()) for collection in fig.axes[0].collections]
    assert bars == [3, 4]  # left: 3 contacts; right: the one it starts in and 3 more
    assert fig.axes[0].get_title() == "walk - both feet down 20% of the time"


def test_the_phase_portrait_names_the_orthants_outside_q_once():
    # O1 and three orthants outside Q, which share one colour
    states = np.array([[0.1, -0.1, -1, 1], [0.1, -0.1, -1, -1], [-0.1, 0.1, 1, 1], [1, 1, 1, 1]])
    fig = plot_phase_portrait(states)
    labels = [text.get_text() for text in fig.axes[0].get_legend().get_texts()]
    assert labels == ["O1", "outside Q"]


def test_a_short_runs_curves_mark_their_points(tmp_path, monkeypatch):
    schedule = plot_assistance_schedule(np.array([200]), np.array([1.4]), np.array([[1.0, 1.0]]))
    assert {line.get_marker() for line in schedule.axes[0].get_lines()} == {"o"}
    long = plot_assistance_schedule(np.arange(100), np.ones(100), np.ones((100, 2)))
    assert {line.get_marker() for line in long.axes[0].get_lines()} == {"None"}
    saved = []
    monkeypatch.setattr(Figure, "savefig", lambda fig, *args, **kwargs: saved.append(fig))
    plot_learning_curves({"p+or": [(np.array([200]), np.array([0.3]))]}, tmp_path / "c.png")
    assert saved[0].axes[0].get_lines()[0].get_marker() == "o"
