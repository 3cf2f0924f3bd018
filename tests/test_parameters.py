"""Each parameter has one home: the engine's declaration (params::SCHEMA, read by
protoimpact.engine.parameters()) and the run's (protoimpact.config.RUN_KEYS); the configuration,
the bodies and the command line's help read them, and every declared range is refused at its ends
before any work."""

from __future__ import annotations

import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from protoimpact import engine
from protoimpact.bodies import BODY_ENGINE_KEYS, FIXED_BY_THE_BODY, BodyRequest
from protoimpact.cli import RUN_FLAGS, build_parser
from protoimpact.config import KEY, RUN_KEYS, ConfigError, RunConfig

sys.path.insert(0, str(Path(__file__).resolve().parent))
import cli_fuzz  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def _probes(r):
    values = [math.nan, math.inf, -math.inf]
    for end in (r.low, r.high):
        if math.isfinite(end):
            values += [end, end - 0.5, end + 0.5, math.nextafter(end, -math.inf), math.nextafter(end, math.inf)]
    return values


def test_the_runs_engine_keys_take_the_engines_ranges():
    """A run key that is an engine parameter accepts a value exactly when the engine's declaration
    does (and tests/test_engine_api.py checks that declaration against what the engine accepts)."""
    engine_keys = [k for k in RUN_KEYS if k.engine]
    assert {k.name for k in engine_keys} >= {"n_sph", "count", "theta", "courant", "accel", "far_ratio"}
    for key in engine_keys:
        p = engine.parameter(key.engine)
        assert key.meaning == p.meaning and key.range == p.range and key.choices == p.choices
        if key.range is None:
            continue
        for value in _probes(key.range):
            value = int(value) if key.kind is int and math.isfinite(value) and value == int(value) else value
            if key.kind is int and not isinstance(value, int):
                continue
            try:
                RunConfig(**{"particles": 2120, key.name: value})
                accepted = True
            except ConfigError:
                accepted = False
            assert accepted == p.contains(value), f"{key.name} = {value!r}: run {accepted}, engine {p.range_text()}"


def test_theta_of_one_is_refused_by_the_configuration():
    # the configuration used to accept θ = 1, which the engine refuses: it failed inside the engine
    with pytest.raises(ConfigError, match=r"theta must be in \(0, 1\), got 1.0"):
        RunConfig(theta=1.0)


def test_every_range_end_is_refused_with_the_keys_name():
    """Each end of each declared range (the fuzz table's bounds) is refused by the configuration, in a
    message that names the key."""
    bounds = cli_fuzz.range_bounds()
    assert {name for name, _, _ in bounds} == {k.name for k in RUN_KEYS if k.range is not None}
    for name, which, value in bounds:
        with pytest.raises(ConfigError, match=re.escape(name)):
            RunConfig(**{"particles": 2120, name: value})


def test_defaults_are_the_declarations():
    config = RunConfig()
    for key in RUN_KEYS:
        assert getattr(config, key.name) == key.default
    # the engine's defaults, except where the run states its own and why
    for key in RUN_KEYS:
        if key.engine and key.name not in ("count", "h_max"):
            assert key.default == engine.parameter(key.engine).default, key.name
    assert KEY["count"].default_reason and KEY["h_max"].default_reason


def test_the_runs_engine_parameters_are_its_engine_keys():
    params = RunConfig(h_max=2.0).engine_params()
    # (keys added since 0.2.0 at their default: 0.2.0's engine parameters)
    assert set(params) == {k.engine for k in RUN_KEYS if k.engine} - {"viscosity", "list_skin", "far_prediction"}
    assert RunConfig(viscosity="balsara").engine_params()["viscosity"] == "balsara"
    assert RunConfig(list_skin=0.2).engine_params()["list_skin"] == 0.2
    assert RunConfig(far_prediction=True).engine_params()["far_prediction"] is True
    assert params["h_max"] == pytest.approx(2.0)  # R_t → R⊕: R_t = R⊕ for the default target (SPEC §2)
    assert params["count"] == "2h" and params["theta"] == engine.parameter("theta").default


def test_the_help_gives_each_flag_its_declared_default():
    sub = next(a for a in build_parser()._actions if a.dest == "command").choices
    for command in ("run", "sweep"):
        helps = {a.dest: a.help for a in sub[command]._actions}
        for key in RUN_FLAGS:
            if key in helps and key != "x":
                assert KEY[key].help() == helps[key], (command, key)
    # nothing in cli.py restates a default of a declared key
    source = (ROOT / "python" / "protoimpact" / "cli.py").read_text()
    for key in RUN_FLAGS:
        assert not re.search(rf'"{key}": \(\w+, ".*default', source), key


def test_a_body_takes_every_engine_parameter_but_those_it_fixes():
    names = [p.name for p in engine.parameters()]
    assert list(BODY_ENGINE_KEYS) == [n for n in names if n not in FIXED_BY_THE_BODY]
    assert set(FIXED_BY_THE_BODY) <= set(names)
    from protoimpact.polytrope import Polytrope

    body = Polytrope.from_mass(0.06, gamma=4.0)
    BodyRequest(n=100, polytrope=body, engine={"leaf_size": 4, "theta": 0.4})
    with pytest.raises(ValueError, match="damping_time"):
        BodyRequest(n=100, polytrope=body, engine={"damping_time": 1.0})
    with pytest.raises(ValueError, match="fewer particles than N_SPH = 32"):  # the engine's default N_SPH
        BodyRequest(n=20, polytrope=body)


def test_initial_smoothing_length_defaults_to_the_engines_convention():
    from protoimpact.bodies import initial_smoothing_length
    from protoimpact.polytrope import Polytrope

    body = Polytrope.from_mass(1.0, gamma=4.0)
    pos = np.array([[0.1, 0.0, 0.0], [0.5, 0.2, 0.0]])
    given = initial_smoothing_length(body, pos, 1e-4, engine.parameter("n_sph").default,
                                     engine.parameter("count").default)
    assert np.array_equal(initial_smoothing_length(body, pos, 1e-4), given)
    assert np.allclose(initial_smoothing_length(body, pos, 1e-4, 32.0, "2h"), 0.5 * given)


def test_a_range_reads_back_from_the_text_its_messages_write():
    from protoimpact.ranges import Range

    for p in engine.parameters():
        if p.range is not None:
            assert Range.parse(p.range.text()) == p.range, p.name
    r = Range.parse("(0, 1]")
    assert not r.contains(0.0) and r.contains(1.0) and not r.contains(math.nan)
    assert Range.parse("(0, ∞]").contains(math.inf) and not Range.parse("(0, ∞)").contains(math.inf)
    for bad in ("0, 1", "(0 1)", "(a, 1)", "[0, 1, 2]"):
        with pytest.raises(ValueError):
            Range.parse(bad)


def test_a_bool_run_key_is_a_flag_and_its_negation():
    """--far-prediction / --no-far-prediction (a bool read as text would make "false" true); left out,
    the config file's value stands."""
    from protoimpact.cli import run_config_from_args

    parser = build_parser()
    base = ["run", "--x", "0.7", "--particles", "2120"]
    assert run_config_from_args(parser.parse_args(base + ["--far-prediction"])).far_prediction is True
    assert run_config_from_args(parser.parse_args(base + ["--no-far-prediction"])).far_prediction is False
    assert run_config_from_args(parser.parse_args(base)).far_prediction is KEY["far_prediction"].default
    with pytest.raises(SystemExit):
        parser.parse_args(base + ["--far-prediction", "false"])
    sweep = parser.parse_args(["sweep", "--x", "0.5,0.7", "--far-prediction", "--out", "s"])
    assert sweep.far_prediction is True
