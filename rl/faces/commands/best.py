"""--best, the option of `evaluate`, `view` and `figures` that takes a run's best policy."""

from __future__ import annotations

import argparse

__all__ = ["add_best"]


def add_best(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--best",
        action="store_true",
        help="the run's best policy (best_policy.pt: in the gait band, then the highest success "
        "rate, gait-band criteria met and median distance, of the training's evaluations, the "
        "top 5 of them evaluated again from 20 starts when training ends), not its final one",
    )
