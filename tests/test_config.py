"""The study's configuration objects (``analysis/study/config.py``) and the command line's translation into them.

The command line builds one frozen dataclass per command from its options; a bad value
raises ``InputError`` naming the field or the statistic's parameter in backticks, and the
command line shows the flag there instead. These tests build configurations from dicts,
check that every default is the command line's, and that the flag (not the parameter)
reaches the user.
"""
from __future__ import annotations

import ast
import dataclasses
import re
from pathlib import Path

import pytest

from analysis import cli
from analysis.cli import build_parser, configuration, flag, main, message
from analysis.errors import InputError
from analysis.paths import ROOT
from analysis.stats import screening
from analysis.study import config as cfg
from analysis.tables import read_table

T3 = Path(__file__).parent / "data" / "paper_table3_pb_analysed.csv"


def parsed(*argv: str):
    """The parsed options of ``python -m analysis ARGV``."""
    return build_parser(argv[0]).parse_args(list(argv))


# ------------------------------------------------------------------------------ from a dict

def test_a_stage_is_built_from_one_flat_dict_with_its_run_options_nested():
    c = cfg.PbConfig.from_dict({"screen_alpha": 0.1, "significant": ("E", "F", "G"), "profile": "tiny",
                                "workers": 2, "overrides": {"max_time_s": 20}})
    assert c.screen_alpha == 0.1 and c.significant == ("E", "F", "G")
    assert c.run == cfg.RunOptions(profile="tiny", workers=2, overrides={"max_time_s": 20})
    assert c.centre == 1 and c.results == cfg.StageConfig.results  # the rest: the declared defaults


def test_the_chain_gives_each_stage_the_values_that_are_its_own():
    c = cfg.ChainConfig.from_dict({"target": 27.0, "significant": ("E", "F", "G"), "best_step": 2,
                                   "reduce_alpha": 0.2, "threads": 1, "stop_after": "bbd"})
    assert c.pb.significant == ("E", "F", "G") and not hasattr(c.pb, "target")
    assert c.steepest.best_step == 2 and c.bbd.reduce_alpha == 0.2
    assert c.steepest.target == c.bbd.target == c.verify.target == 27.0
    assert all(s.run == c.pb.run for s in c.stages().values()) and c.stop_after == "bbd"
    assert list(c.stages()) == list(cfg.STAGE_CONFIGS)


@pytest.mark.parametrize("kind, values, field", [
    (cfg.PbConfig, {"screen_alpha": 1.5}, "screen_alpha"),
    (cfg.BbdConfig, {"reduce_alpha": 0.0}, "reduce_alpha"),
    (cfg.BbdConfig, {"rule": "reference"}, "rule"),
    (cfg.BbdConfig, {"reference": {"E": 0.3}}, "reference"),
    (cfg.VerifyStageConfig, {"alpha": 2.0}, "alpha"),
    (cfg.SteepestConfig, {"steps": 1}, "steps"),
    (cfg.PbConfig, {"workers": 0}, "workers"),
    (cfg.PbConfig, {"threads": 0}, "threads"),
    (cfg.RunOptions, {"timeout_s": -1.0}, "timeout_s"),
    (cfg.RunOptions, {"overrides": {"seed": 3}}, "overrides"),
    (cfg.RunOptions, {"overrides": {"max_time_s": "x"}}, "overrides"),
    (cfg.ModelErrorRunConfig, {"variant": "measured", "seeds": 1}, "seeds"),
    (cfg.DeriveConfig, {"spheres": 7}, "spheres"),
    (cfg.BenchConfig, {"workers": 0}, "workers"),
    (cfg.RsmConfig, {"table": T3, "response": "y", "factors": ("E",), "reference": {"E": 1.0}}, "reference"),
    (cfg.DiscrepancyConfig, {"measured": T3, "simulated": T3, "pair": "quinoa-PLA"}, "pair"),
    (cfg.ChainConfig, {"stop_after": "nowhere"}, "stop_after"),
    (cfg.ChainConfig, {"no_such_option": 1}, "no_such_option"),
    (cfg.PbConfig, {"target": 28.0}, "target"),  # pb does not compare with the target
])
def test_an_invalid_value_raises_with_the_field_name(kind, values, field):
    with pytest.raises(InputError, match=f"`{field}`"):
        kind.from_dict(values)


def test_configurations_are_frozen():
    c = cfg.SteepestConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        c.steps = 3  # type: ignore[misc]


def test_every_configuration_documents_its_fields():
    """Each field has an entry ``name : type`` under Attributes in its class's docstring (numpydoc)."""
    for kind in vars(cfg).values():
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            documented = {name for names in re.findall(r"^    ([\w, ]+) : ", kind.__doc__ or "", re.M)
                          for name in names.split(", ")}
            missing = [name for name in kind.__dict__.get("__annotations__", {}) if name not in documented]
            assert not missing, f"{kind.__name__}: fields without a docstring entry: {missing}"


# ------------------------------------------------------------------------------ the command line's translation

@pytest.mark.parametrize("argv, kind", [
    (["stage", "pb"], cfg.PbConfig), (["stage", "steepest"], cfg.SteepestConfig), (["stage", "bbd"], cfg.BbdConfig),
    (["stage", "verify"], cfg.VerifyStageConfig), (["stage", "report"], cfg.ReportConfig), (["chain"], cfg.ChainConfig),
    (["model-error", "summary"], cfg.ModelErrorSummaryConfig), (["model-error", "derive"], cfg.DeriveConfig),
    (["model-error", "bench"], cfg.BenchConfig),
])
def test_the_command_lines_defaults_are_the_configurations(argv, kind):
    assert configuration(kind, parsed(*argv)) == kind()


def test_options_become_typed_values():
    c = configuration(cfg.ChainConfig, parsed("chain", "--significant", "E,F,G", "--start", "E=0.2", "--timeout",
                                              "60", "--set", "max_time_s=20", "--optimum", ""))
    assert c.pb.significant == ("E", "F", "G") and c.steepest.start == {"E": 0.2}
    assert c.verify.run.timeout_s == 60.0 and c.verify.run.overrides == {"max_time_s": 20}
    assert c.bbd.optimum is None  # an empty point is no point
    d = configuration(cfg.SteepestDesignConfig, parsed("design", "steepest", "--factors", "E,F", "--start",
                                                       "0.2,0.3", "--step", "0.1,0.05", "--steps", "3",
                                                       "--base-seed", "1", "--out", "x.csv"))
    assert d.start == (0.2, 0.3) and d.step == (0.1, 0.05) and d.direction is None
    s = configuration(cfg.ScreenConfig, parsed("screen", "t.csv", "--response", "y", "--dummies", ""))
    assert s.dummies == () and s.factors is None  # '' for no dummies; not given: found in the table
    r = configuration(cfg.RsmConfig, parsed("rsm", "t.csv", "--response", "y", "--factors", "E,F", "--no-lack-of-fit"))
    assert r.require_lack_of_fit is False and r.as_json is False


def _help(capsys, words: list[str]) -> str:
    with pytest.raises(SystemExit):
        main([*words, "--help"])
    return capsys.readouterr().out


@pytest.mark.parametrize("words", list(cli.CONFIGS), ids=str)
def test_every_field_is_the_flag_it_is_called_by(capsys, words):
    """message() names a field by its flag: every field of a command's configuration is one of its options."""
    kind = cli.CONFIGS[words][0]
    kinds = [kind, *(cfg.STAGE_CONFIGS.values() if kind is cfg.ChainConfig else ())]
    names = {f.name for k in kinds for f in dataclasses.fields(k)} - {"run", "pb", "steepest", "bbd", "verify"}
    if any(f.name == "run" for k in kinds for f in dataclasses.fields(k)):
        names |= {f.name for f in dataclasses.fields(cfg.RunOptions)}
    text = _help(capsys, words.split())
    names -= {"table", "design", "run_dir", "variant"}  # positionals: named by no flag
    if kind is cfg.ChainConfig:  # the chain offers the stages' decisions, not every option of each stage
        names -= {"factors", "dummies", "centre", "matrix", "steps", "repeats", "alpha"}

    # a field that its option turns off is named as turned off (`require_lack_of_fit=False`)
    missing = [name for name in sorted(names) if flag(name) not in text and flag(f"{name}=False") not in text]
    assert not missing, f"{words}: fields that are no option: {missing}"


def test_a_statistics_parameter_is_shown_as_the_flag(capsys):
    # stats names its parameter ...
    with pytest.raises(InputError, match="^`alpha`: 1.5 is not between 0 and 1$"):
        screening.screen(read_table(T3), "angle_deg", alpha=1.5)
    # ... the user reads the flag, and its allowed range
    assert main(["screen", str(T3), "--response", "angle_deg", "--alpha", "1.5"]) == 2
    assert capsys.readouterr().err == "error: --alpha: 1.5 is not between 0 and 1\n"


@pytest.mark.parametrize("text, command, shown", [
    ("`alpha`: 2 is not between 0 and 1", "screen", "--alpha: 2 is not between 0 and 1"),
    ("`alpha`: 2 is not between 0 and 1", "stage pb", "--screen-alpha: 2 is not between 0 and 1"),
    ("`alpha`: 2 is not between 0 and 1", "stage bbd", "--reduce-alpha: 2 is not between 0 and 1"),
    ("`measured`: 0 cannot be a reference", "stage verify", "--target: 0 cannot be a reference"),
    ("`n_centre`: a Box-Behnken design needs at least 1 centre point", "design bbd",
     "--centre: a Box-Behnken design needs at least 1 centre point"),
    ("`low`/`high`: factor E: low must be below high", "design bbd", "--low/--high: factor E: low must be below high"),
    ("`start`: expected 3 values (one per factor of `symbols`)", "design steepest",
     "--start: expected 3 values (one per factor of --factors)"),
    ("`timeout_s`: 0 is not a positive number of seconds", "run", "--timeout: 0 is not a positive number of seconds"),
    ("`overrides` seed: set by the design table", "run", "--set seed: set by the design table"),
    ("the table has none (pass `require_lack_of_fit=False` to skip it)", "rsm",
     "the table has none (pass --no-lack-of-fit to skip it)"),
    ("`n_initial`: 3 runs; (`n_verify`)", "calibrate", "--initial: 3 runs; (--verify-runs)"),
    ("column 'x': no number", "screen", "column 'x': no number"),  # no parameter: as it is
])
def test_message_puts_the_flag_in_place_of_the_parameter(text, command, shown):
    assert message(InputError(text), command) == shown


def test_a_stage_error_names_the_stage_flag_through_the_command_line(tmp_path, capsys):
    assert main(["stage", "pb", "--results", str(tmp_path), "--screen-alpha", "1.5"]) == 2
    assert capsys.readouterr().err == "error: --screen-alpha: 1.5 is not between 0 and 1\n"
    assert not any(tmp_path.iterdir())  # refused before anything ran


def _input_error_texts(path: Path) -> list[tuple[int, str]]:
    """The literal text of every ``InputError(...)`` message of a module (f-strings' constant parts)."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "InputError" and node.args:
            parts = [n.value for n in ast.walk(node.args[0])
                     if isinstance(n, ast.Constant) and isinstance(n.value, str)]
            found.append((node.lineno, "".join(parts)))
    return found


def test_statistics_errors_name_parameters_not_flags():
    offenders = [f"{p.relative_to(ROOT)}:{line}: {text}" for p in sorted((ROOT / "analysis" / "stats").glob("*.py"))
                 for line, text in _input_error_texts(p) if "--" in text]
    assert not offenders, "name the function's parameter in backticks (`alpha`), not the flag:\n" + "\n".join(offenders)


def test_the_scan_finds_a_flag_in_a_message(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text('def f(a):\n    raise InputError(f"--alpha: {a} is not between 0 and 1")\n')
    assert _input_error_texts(bad) == [(2, "--alpha:  is not between 0 and 1")]
