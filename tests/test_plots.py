"""The orthant timeline (one row per orthant visited, Q's states first) and the footfall
diagram (a bar per contact)."""

import numpy as np

from toolbox.compass import CompassWalker
from toolbox.hybrid import simulate_step
from toolbox.limit_cycle import find_limit_cycle
from toolbox.plots import plot_footfalls, plot_orthant_timeline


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
