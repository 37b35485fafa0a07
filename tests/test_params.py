"""Validation of the simulation's parameter files (pure Python: no YADE needed)."""
from __future__ import annotations


import pytest

from analysis.contract import params as P
from tests.yaderun import MIDDLE


def test_factors_only_resolves_to_the_default_profile() -> None:
    """No profile given: DEFAULT_PROFILE, the paper's geometry, its moduli and the paper's 25 % time step."""
    p = P.resolve(dict(MIDDLE))
    assert p["profile"] == P.DEFAULT_PROFILE and p["n_grains"] == 7000
    assert p["young_quinoa"] == P.PROFILES[P.DEFAULT_PROFILE]["young_quinoa"]
    assert p["timestep_fraction"] == 0.25
    assert p["chassis_diameter"] == 0.05 and p["outlet_diameter"] == 0.01 and p["outlet_height"] == 0.05
    assert set(p) == set(P.SPECS) | {"profile"}


def test_paper_profile_has_the_papers_moduli() -> None:
    p = P.resolve(dict(MIDDLE, profile="paper"))
    assert p["young_quinoa"] == 390e6 and p["young_pla"] == 2350e6 and p["n_grains"] == 7000
    assert {k: v for k, v in p.items() if not k.startswith("young") and k != "profile"} == \
        {k: v for k, v in P.resolve(dict(MIDDLE)).items() if not k.startswith("young") and k != "profile"}


def test_override_and_profile() -> None:
    p = P.resolve(dict(MIDDLE, profile="tiny", n_grains=123))
    assert p["profile"] == "tiny" and p["n_grains"] == 123


@pytest.mark.parametrize("key,value,fragment", [
    ("mu_s_qq", -0.1, "[0, inf]"),
    ("mu_r_qp", -1e-3, "[0, inf]"),
    ("restitution_qq", 0.0, "(0, 1]"),
    ("restitution_qp", 1.2, "(0, 1]"),
    ("poisson_quinoa", 0.5, "[0, 0.5)"),
    ("poisson_pla", -0.1, "[0, 0.5)"),
    ("n_grains", 0, "[1,"),
    ("n_grains", 10.5, "integer"),
    ("young_quinoa", 0.0, "(0, inf]"),
    ("young_pla", -5e6, "(0, inf]"),
    ("mu_s_qp", "0.4", "not a number"),
])
def test_bad_values_name_key_and_range(key: str, value, fragment: str) -> None:
    with pytest.raises(P.ParamError) as exc:
        P.resolve(dict(MIDDLE, **{key: value}))
    assert key in str(exc.value) and fragment in str(exc.value)


def test_missing_and_unknown_keys() -> None:
    raw = dict(MIDDLE)
    del raw["restitution_qp"]
    with pytest.raises(P.ParamError, match="missing key 'restitution_qp'.*\\(0, 1\\]"):
        P.resolve(raw)
    with pytest.raises(P.ParamError, match="unknown key 'mu_s_q'"):
        P.resolve(dict(MIDDLE, mu_s_q=0.3))
    with pytest.raises(P.ParamError, match="profile"):
        P.resolve(dict(MIDDLE, profile="huge"))


def test_fast_profile_differs_from_paper_only_in_its_measured_savings() -> None:
    # benchmarks/fidelity.py measures each of these against the paper's value
    fast, paper = P.PROFILES["fast"], P.PROFILES["paper"]
    assert {k for k in paper if fast[k] != paper[k]} == {"young_quinoa", "young_pla"}
    assert fast["young_pla"] / fast["young_quinoa"] == pytest.approx(paper["young_pla"] / paper["young_quinoa"],
                                                                   rel=0.01)


def test_same_run_accepts_an_echo_without_a_later_setting_at_its_legacy_value() -> None:
    new = P.resolve(dict(MIDDLE, full_heap_ratio=0.0))
    old = {k: v for k, v in new.items() if k not in ("full_heap_ratio", "full_heap_window_s")}
    assert P.same_run(new, new) and P.same_run(old, new)
    assert not P.same_run(old, P.resolve(dict(MIDDLE)))  # the paper profile stops a full heap: not legacy
    assert not P.same_run(dict(new, mu_s_qq=0.3), new)
    assert not P.same_run(dict(new, extra=1), new) and not P.same_run(None, new)
    del old["mu_s_qq"]  # a key without a legacy value may not be missing
    assert not P.same_run(old, new)


def test_grain_spheres_is_six_in_every_profile_and_a_legacy_setting() -> None:
    assert P.PROFILES and all(prof["grain_spheres"] == 6 for prof in P.PROFILES.values())
    assert P.SETTINGS["grain_spheres"].legacy == 6 and P.SETTINGS["grain_spheres"].unit == "1"
    six = P.resolve(dict(MIDDLE))
    old = {k: v for k, v in six.items() if k != "grain_spheres"}  # a run made before the setting existed
    assert P.same_run(old, six)
    assert not P.same_run(old, P.resolve(dict(MIDDLE, grain_spheres=12)))
    assert P.resolve(dict(MIDDLE, grain_spheres=12))["grain_spheres"] == 12


@pytest.mark.parametrize("n,fragment", [(7, "even integers"), (13, "even integers"), (4, "[6, 64]"),
                                        (66, "[6, 64]"), (12.5, "integer")])
def test_grain_spheres_outside_the_allowed_values_is_named(n, fragment: str) -> None:
    with pytest.raises(P.ParamError) as exc:
        P.resolve(dict(MIDDLE, grain_spheres=n))
    assert "grain_spheres" in str(exc.value) and fragment in str(exc.value)


def test_effective_profile_names_the_physics_a_run_had() -> None:
    """A `fast` run with `mid`'s moduli is `mid` (the profile check's runs); an odd one is custom."""
    mid = {k: P.PROFILES["mid"][k] for k in ("young_quinoa", "young_pla")}
    run = P.resolve(dict(MIDDLE, profile="fast", **mid, **P.REDUCED_HEAP, seed=7, max_time_s=3.0))
    assert P.effective_profile(run) == "mid"
    assert P.profile_overrides(run) == {**mid, **P.REDUCED_HEAP, "max_time_s": 3.0}  # seed is no override
    for name in P.PROFILES:  # every profile is itself, whatever its seed, size and geometry
        assert P.effective_profile(P.resolve(dict(MIDDLE, profile=name, seed=9, n_grains=50))) == name
        assert P.profile_overrides(P.resolve(dict(MIDDLE, profile=name, seed=9))) == {}
    odd = P.resolve(dict(MIDDLE, profile="fast", young_quinoa=3.3e6))
    assert P.effective_profile(odd) == "custom" and P.profile_overrides(odd) == {"young_quinoa": 3.3e6}
    assert P.effective_profile(P.resolve(dict(MIDDLE, profile="mid", rolling_stability=0.2))) == "custom"
    # the factors A-H are the design's, not a profile's
    assert P.effective_profile(P.resolve(dict(MIDDLE, profile="mid", mu_s_qq=0.9))) == "mid"


def test_effective_profile_of_an_echo_without_a_later_setting() -> None:
    p = P.resolve(dict(MIDDLE, profile="fast"))
    assert P.effective_profile({k: v for k, v in p.items() if k != "grain_spheres"}) == "fast"  # legacy 6
    assert P.effective_profile({k: v for k, v in p.items() if k != "rolling_stability"}) == "custom"


def test_a_parameter_file_that_is_not_utf8_is_a_param_error(tmp_path) -> None:
    f = tmp_path / "latin1.json"
    f.write_bytes('{"mu_s_qq": 0.47, "note": "gr\u00e4in"}'.encode("latin-1"))
    with pytest.raises(P.ParamError, match="not UTF-8") as exc:
        P.read_file(f)
    assert str(f) in str(exc.value)
    with pytest.raises(P.ParamError, match="cannot be read"):
        P.read_file(tmp_path)  # a directory
