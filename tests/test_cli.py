"""The command line: JSON contracts, readable output and one-line errors with exit code 2."""

import argparse
import json

import pytest

import guidewalk


def run(capsys, *argv):
    code = guidewalk.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_analyze_compass_json(capsys):
    code, out, _ = run(
        capsys, "analyze", "compass", "--params", "goswami", "--slope", "0.0525", "--json"
    )
    assert code == 0
    result = json.loads(out)
    assert result["fixed_point"] == pytest.approx(
        [0.218775, -0.323775, -1.092867, -0.376135], abs=1e-6
    )
    assert len(result["pre_impact"]) == 4
    assert result["period"] == pytest.approx(0.73446, abs=1e-5)
    assert result["speed"] == pytest.approx(result["step_length"] / result["period"])
    assert all(len(m) == 2 for m in result["floquet_multipliers"])
    assert result["stable"] is True


def test_analyze_compass_table(capsys, tmp_path):
    figure = tmp_path / "cycle.png"
    code, out, _ = run(capsys, "analyze", "compass", "--figure", str(figure))
    assert code == 0 and "period" in out and "stable       yes" in out
    assert figure.stat().st_size > 10_000


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["analyze", "compass", "--params", "drake"], "unknown compass preset"),
        (["analyze", "compass", "--leg-mass", "-1"], "leg_mass must be positive"),
        (["analyze", "compass", "--b", "0"], "b must be positive"),
        (["analyze", "compass", "--slope", "1.6"], "slope must lie in [0, pi/2)"),
        (["analyze", "compass", "--slope", "-0.1"], "slope must lie in [0, pi/2)"),
        (["analyze", "compass", "--slope", "0.3"], "no limit cycle found"),
        (["analyze", "symbolic", "--model", "atlas"], "unknown test model"),
        (["automaton", "validate", "--automaton", "nope"], "unknown automaton variant"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(capsys, argv, message):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("guidewalk: error: ") and message in err


def test_analyze_symbolic_json(capsys):
    code, out, _ = run(capsys, "analyze", "symbolic", "--model", "bolt", "--states", "50", "--json")
    result = json.loads(out)
    assert code == 0 and result["states"] == 50
    assert result["max_error_M"] < 1e-9 and result["max_error_bias"] < 1e-9


def test_automaton_validate_json(capsys):
    code, out, _ = run(
        capsys, "automaton", "validate", "--params", "goswami", "--slope", "0.0525", "--json"
    )
    result = json.loads(out)
    assert code == 0
    assert result["orbit_orthants"] == ["+---", "O1", "O2", "O3", "O4"]
    assert result["reset"] == {
        "orthant": "+---",
        "is_O1": False,
        "is_reset_target": False,
        "reachable_from_O4": result["reset"]["reachable_from_O4"],
    }
    assert len(result["transitions"]) == 64
    outside = [t for t in result["transitions"] if t["possible"] and not t["in_E"]]
    assert outside and all("state" in t["counterexample"] for t in outside)
    assert [v["kind"] for v in result["violations"]] == ["invariant", "reset"]


def test_demo_writes_figure_and_summary(capsys, tmp_path):
    code, out, _ = run(capsys, "demo", "--out", str(tmp_path), "--steps", "400")
    assert code == 0
    assert (tmp_path / "limit_cycle.png").exists()
    assert "Automaton 'paper'" in out and "sends O4 to +--- (not its target)" in out
    assert "sends O4 to O0 (the automaton's reset target)" in out
    assert "no violations: the limit cycle follows this automaton" in out
    assert "Model p+or on the compass walker: 400 steps" in out and "final policy" in out
    assert (tmp_path / "learning_curve.png").exists() and (tmp_path / "p+or" / "policy.pt").exists()


def test_automaton_validate_gives_the_verdict_first_and_the_detail_on_request(capsys):
    code, out, _ = run(capsys, "automaton", "validate")
    lines = out.splitlines()
    assert code == 0 and lines[0] == "Automaton 'paper': 2 violations"
    assert lines[1].startswith("  violation: the orbit enters +---")
    assert lines[2].startswith("  violation: heel strike sends O4 to +---")
    assert len(lines) < 10 and "(--verbose lists them)" in out
    _, verbose, _ = run(capsys, "automaton", "validate", "--verbose")
    assert verbose.splitlines()[:3] == lines[:3]
    assert sum("E has no edge" in line for line in verbose.splitlines()) == 40


def test_automaton_validate_help_names_the_choices_and_which_default_is_which(capsys):
    with pytest.raises(SystemExit):
        guidewalk.main(["automaton", "validate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "--automaton {harnack,paper,corrected}" in text
    assert "(default: paper, the paper's as written)" in text
    assert "the reward's default automaton, which `train --automaton` sets, is harnack" in text


def every_parser(parser, name="guidewalk"):
    """(name, parser) of `parser` and of all its subcommands."""
    yield name, parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for word, sub in action.choices.items():
                yield from every_parser(sub, f"{name} {word}")


def test_every_help_shows_the_defaults_and_no_doubled_percent():
    for name, parser in every_parser(guidewalk.build_parser()):
        assert "%%" not in parser.format_help(), name
        stated = (
            action
            for action in parser._actions
            if action.option_strings
            and not isinstance(action.default, bool | type(None))
            and action.default != argparse.SUPPRESS
        )
        for action in stated:
            shown = parser._get_formatter()._get_help_string(action)
            assert "(default: " in shown, (name, action.option_strings)


def test_evaluate_help_shows_the_percent_and_the_episodes_default(capsys):
    with pytest.raises(SystemExit):
        guidewalk.main(["evaluate", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "bootstrap 95 % interval" in text and "perturbed starts (default: 20)" in text
