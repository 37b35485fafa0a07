"""Every input of the repose simulation, declared once: default, unit, allowed range.

Pure Python (no yade, no numpy) so that both the YADE scripts and the analysis
package can validate a parameter set the same way.

A parameter file (JSON object) must give the eight Table-2 factors A-H; every
other key is optional and falls back on the named profile (``profile``, default
``DEFAULT_PROFILE`` below; docs/model.md "Profiles").  Unknown keys are errors, so a
typo never silently runs the default.  Example: docs/examples/params_tiny.json.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Spec:
    """One input: unit, allowed interval and whether the ends are allowed."""

    unit: str
    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False
    doc: str = ""
    # A setting added after runs were made: the value that behaves as before it existed,
    # so a finished run whose echo lacks the key still counts as the same run.
    legacy: float | None = None

    def interval(self) -> str:
        """The allowed range in interval notation, e.g. ``(0, 1]``."""
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open else "]"
        hi = "inf" if math.isinf(self.hi) else f"{self.hi:g}"
        return f"{left}{self.lo:g}, {hi}{right}"

    def contains(self, x: float) -> bool:
        """True when ``x`` lies in the allowed interval."""
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below


INF = math.inf

# The Table-2 factors (symbol A-H); required in every parameter file.
FACTORS: dict[str, Spec] = {
    "poisson_quinoa": Spec("1", 0.0, 0.5, hi_open=True, doc="A: Poisson's ratio of quinoa"),
    "poisson_pla": Spec("1", 0.0, 0.5, hi_open=True, doc="B: Poisson's ratio of PLA"),
    "restitution_qq": Spec("1", 0.0, 1.0, lo_open=True, doc="C: restitution quinoa-quinoa"),
    "restitution_qp": Spec("1", 0.0, 1.0, lo_open=True, doc="D: restitution quinoa-PLA"),
    "mu_s_qq": Spec("1", 0.0, INF, doc="E: static friction quinoa-quinoa"),
    "mu_s_qp": Spec("1", 0.0, INF, doc="F: static friction quinoa-PLA"),
    "mu_r_qq": Spec("1", 0.0, INF, doc="G: rolling friction quinoa-quinoa"),
    "mu_r_qp": Spec("1", 0.0, INF, doc="H: rolling friction quinoa-PLA"),
}

# Non-factor settings; every profile gives all of them.
SETTINGS: dict[str, Spec] = {
    "seed": Spec("1", 0, 2**31 - 1, integer=True, doc="seed of the generation RNG"),
    "n_grains": Spec("1", 1, 10**7, integer=True, doc="grains generated"),
    "young_quinoa": Spec("Pa", 0.0, INF, lo_open=True, doc="Young's modulus of quinoa"),
    "young_pla": Spec("Pa", 0.0, INF, lo_open=True, doc="Young's modulus of PLA"),
    "density_quinoa": Spec("kg/m^3", 0.0, INF, lo_open=True, doc="particle density of quinoa"),
    "density_pla": Spec("kg/m^3", 0.0, INF, lo_open=True, doc="density of PLA"),
    "grain_length": Spec("m", 0.0, INF, lo_open=True, doc="grain length (x)"),
    "grain_width": Spec("m", 0.0, INF, lo_open=True, doc="grain width (y)"),
    "grain_thickness": Spec("m", 0.0, INF, lo_open=True, doc="grain thickness (z)"),
    "grain_spheres": Spec("1", 6, 64, integer=True,
                          doc="member spheres of a grain, equal, on an ellipse in its mid-plane; even "
                              "(the ring is then symmetric about both axes and the extents exact)",
                          legacy=6),
    "timestep_fraction": Spec("1", 0.0, 1.0, lo_open=True, doc="time step / Rayleigh time step"),
    "chassis_diameter": Spec("m", 0.0, INF, lo_open=True, doc="diameter of the chassis disc"),
    "outlet_diameter": Spec("m", 0.0, INF, lo_open=True, doc="inner diameter of the funnel outlet"),
    "outlet_height": Spec("m", 0.0, INF, lo_open=True, doc="funnel outlet above the chassis top"),
    "funnel_top_diameter": Spec("m", 0.0, INF, lo_open=True, doc="inner diameter of the funnel top"),
    "funnel_half_angle_deg": Spec("deg", 0.0, 90.0, lo_open=True, hi_open=True,
                                  doc="angle of the funnel wall to its axis"),
    "generation_rate": Spec("1/s", 0.0, INF, lo_open=True, doc="grains generated per second"),
    "full_heap_ratio": Spec("1", 0.0, 1.0,
                            doc="stop feeding once the grains on the chassis grew by less than this "
                                "fraction of the grains that left the funnel over full_heap_window_s "
                                "(the heap is full: the rest would fall off); 0 feeds all n_grains",
                            legacy=0.0),
    "full_heap_window_s": Spec("s", 0.0, INF, lo_open=True,
                               doc="window over which the heap's growth is judged", legacy=0.2),
    "rolling_stability": Spec("1", 0.0, 1.0, lo_open=True,
                              doc="k_r = s^2 I / (2 dt^2) for every rolling spring, I the clump's smallest "
                                  "moment of inertia: a spring between two free grains has omega dt = s; the "
                                  "moment reaches its cap mu_r R_arm |F_n| after a turn of mu_r R_arm |F_n| / k_r "
                                  "(docs/model.md)"),
    "ke_threshold": Spec("1", 0.0, INF, lo_open=True,
                         doc="rest: kinetic energy per grain / (m g L) below this"),
    "rest_window_s": Spec("s", 0.0, INF, lo_open=True, doc="rest must hold this long"),
    "funnel_left_fraction": Spec("1", 0.0, 1.0,
                                 doc="rest may leave at most this fraction of the grains fed resting in the "
                                     "funnel (a grain lodged on its wall); more is a jam and the run goes on",
                                 legacy=0.0),
    "max_time_s": Spec("s", 0.0, INF, lo_open=True, doc="safety net on simulated time"),
    "checkpoint_interval_s": Spec("s", 0.0, INF, lo_open=True, doc="simulated time between checkpoints"),
    "rolling_model": Spec("1", 0, 2, integer=True,
                          doc="rolling resistance: 2 EDEM's standard rolling friction, the paper's (a constant "
                              "torque mu_r |F_n| R_i against each grain's own rotation, R_i from the contact point "
                              "to its centre of mass); 0 the earlier model (a spring on the grains' relative "
                              "rotation capped at mu_r R_arm |F_n|, R_arm the grain's mean arm); 1 that spring "
                              "capped with each contact's own arm (docs/model.md \"Rolling\")", legacy=0),
    "rolling_fix_period": Spec("steps", 1, 10**6, integer=True,
                               doc="steps between rolling passes (quinoa.Model.fix_rolling): rolling_model 2 "
                                   "applies k times the torque every k steps (2: grain-on-grain impacts within "
                                   "2.7 % of theory, 0.8 % every step); 0 and 1 need 1 (docs/model.md \"Rolling\")"),
}

SPECS: dict[str, Spec] = {**FACTORS, **SETTINGS}
UNITS: dict[str, str] = {k: s.unit for k, s in SPECS.items()} | {"profile": "name"}

# Middle levels of Table 2, used by contact checks and as the profiles' reference point.
TABLE2_MIDDLE: dict[str, float] = {
    "poisson_quinoa": 0.25, "poisson_pla": 0.36, "restitution_qq": 0.38, "restitution_qp": 0.50,
    "mu_s_qq": 0.47, "mu_s_qp": 0.49, "mu_r_qq": 0.12, "mu_r_qp": 0.11,
}

_PAPER: dict[str, Any] = {
    "seed": 1,
    "n_grains": 7000,                  # paper: "7,000 particles were generated"
    "young_quinoa": 390e6,             # Table 1
    "young_pla": 2350e6,               # Table 1
    "density_quinoa": 870.0,           # Table 1 (printed 0.87, i.e. g/cm^3)
    "density_pla": 1230.0,             # Table 1 (printed 1.23)
    "grain_length": 1.8e-3,            # paper's model grain
    "grain_width": 1.7e-3,
    "grain_thickness": 1.1e-3,
    "grain_spheres": 6,                # paper's model grain: six spheres on the rim
    # The paper's repose model: 25 % of the Rayleigh step (its general settings say 20 %); the
    # contact checks against theory hold at 25 % (tests/test_yade_contacts.py, docs/model.md).
    "timestep_fraction": 0.25,
    "chassis_diameter": 50e-3,
    "outlet_diameter": 10e-3,
    "outlet_height": 50e-3,
    "funnel_top_diameter": 40e-3,      # not in the paper: see docs/model.md "Geometry"
    "funnel_half_angle_deg": 30.0,     # not in the paper: see docs/model.md "Geometry"
    # The lab pours the sample into the funnel: the heap is fed at the outlet's dense
    # discharge (Beverloo, ~2,900 grains/s).  3,000/s passes the funnel as a dilute
    # stream (about 290 grains in it; 5,000/s also stayed dilute): see docs/model.md
    # "Generation and stop".
    "generation_rate": 3000.0,
    "full_heap_ratio": 0.05,           # n_grains is a cap: a full heap on 50 mm needs fewer
    "full_heap_window_s": 0.2,
    # The stiffest rolling spring the step allows, with margin: omega dt = 0.3 (docs/model.md "Rolling").
    "rolling_stability": 0.3,
    # Rest: the largest of 3e-3..1e-4 keeping apex within 0.05 deg, flank within 0.3 deg of final on both full-size
    # `mid` traces (calibrated_point paper_s1/s2): at 1e-3 apex <= 0.0002 deg, flank <= 0.28 deg (1.5e-3: 0.66),
    # wall saved 10.4 % / 5.8 %. Confirmed on the final model: proof run paper_s1 continued from t = 2.45 s to 1e-4
    # (results/rest_threshold/continued/): at 1e-3 apex <= 0.023 deg, flank <= 0.27 deg of its final (0.29 at the
    # run's own stop), 6.0 % of its wall saved. `.venv/bin/python benchmarks/rest_threshold.py` (results/rest_threshold/).
    "ke_threshold": 1e-3,
    "rest_window_s": 0.05,
    # One to five grains left above the outlet (most on the apex of a heap as high as the 10 mm outlet)
    # held 7 of 24 reduced `fast` runs at the high point
    # 0.6-6.2 s past the heap's rest while it crept or a last grain landed on the apex (apex at the
    # 1 % stop minus final -0.46..+3.34 deg): results/rest_threshold/funnel_left.md.
    "funnel_left_fraction": 0.01,
    "max_time_s": 12.0,
    "checkpoint_interval_s": 0.05,
    # EDEM's standard rolling friction, the paper's model: on the reduced heap it stands the heap
    # +1.7 deg (low point) and +8.3 deg (high) above the relative-rotation spring
    # (results/fixed_model). Every 2nd step with twice the torque: grain-on-grain impacts within 2.7 % of
    # the constant torque's spin loss (every step 0.8 %, every 4th 5.7 %: results/rolling_period), the pass
    # at about the spring's cost (results/speed/rolling_pass_edem_reduced.json; docs/speed.md).
    "rolling_model": 2,
    "rolling_fix_period": 2,
}

# `tiny`: for tests only -- 500 grains on a 20 mm chassis 10 mm under the outlet, soft
# grains (E = 5 / 30 MPa).  Not a physics choice: a heap a test can afford.
_TINY: dict[str, Any] = _PAPER | {
    "n_grains": 500,
    "young_quinoa": 5e6,
    "young_pla": 30e6,
    "chassis_diameter": 20e-3,
    "outlet_height": 10e-3,
    "funnel_top_diameter": 24e-3,
    "generation_rate": 2000.0,
    "max_time_s": 2.0,
    "checkpoint_interval_s": 0.1,
}

# `fast`: the paper's geometry, grains and contact inputs with the savings that leave the
# angle where it is (benchmarks/fidelity.py measures each; docs/speed.md): soft grains
# (E = 2 / 12 MPa, the paper's quinoa:PLA ratio kept near 6).  The time step stays at
# 0.25 T_R: at 0.35 fewer grains stayed on a small chassis, at 0.50 a heap blew apart.
_FAST: dict[str, Any] = _PAPER | {
    "young_quinoa": 2e6,
    "young_pla": 12e6,
}

# `mid`: between the two, E = 20 / 120 MPa, a step sqrt(10) = 3.2 times shorter than
# `fast`'s (the old model's modulus study put 20 MPa nearer `paper` than 2 MPa, within its
# noise).  The profile comparison (DEFAULT_PROFILE below) measures it beside `fast`.
_MID: dict[str, Any] = _PAPER | {
    "young_quinoa": 20e6,
    "young_pla": 120e6,
}

PROFILES: dict[str, dict[str, Any]] = {"paper": _PAPER, "fast": _FAST, "mid": _MID, "tiny": _TINY}

# The reduced heap of the fidelity and model-error comparisons, set over any profile: the
# `tiny` geometry (20 mm chassis 10 mm under the outlet, 24 mm funnel top), 600 grains.
# Its angle is not the 50 mm chassis's: only differences between groups are compared.  With
# the full 50 mm drop a 20 mm chassis holds no heap at the low point (4 of 975 grains stayed).
REDUCED_HEAP: dict[str, Any] = {"chassis_diameter": 0.02, "outlet_height": 0.01,
                                "funnel_top_diameter": 0.024, "n_grains": 600}
# The rule (analysis.fidelity_studies.choose_profile): the cheapest profile whose mean paired
# difference to `paper` is within +-1 deg at both design points (benchmarks/fidelity.py --study
# profile --out results/profile_check; reduced heap, outlet 12 mm, apex angle, 25 seed pairs a
# point).  Under EDEM's rolling torque it chose `mid`: -0.82 +- 0.88 deg at the low point and
# -0.89 +- 1.02 deg at the high point (95 % intervals); `fast`, -2.43 +- 0.79 and -1.50 +- 0.87,
# failed it at both (docs/model.md "Profiles").  tests/test_fidelity_study.py holds this
# constant to the committed verdict.
DEFAULT_PROFILE = "mid"


class ParamError(ValueError):
    """A parameter file that cannot be run; the message names the key and allowed range."""


def read_file(path: str | Path) -> dict[str, Any]:
    """The JSON object of a parameter file, unvalidated; ``ParamError`` if unreadable."""
    try:
        raw = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ParamError(f"parameter file {path} does not exist")
    except json.JSONDecodeError as exc:
        raise ParamError(f"parameter file {path} is not valid JSON: {exc}")
    except UnicodeDecodeError as exc:
        raise ParamError(f"parameter file {path} is not UTF-8 text (byte {exc.start}: {exc.reason})")
    except OSError as exc:
        raise ParamError(f"parameter file {path} cannot be read: {exc.strerror or exc}")
    if not isinstance(raw, dict):
        raise ParamError("parameter file must hold a JSON object of key: value")
    return raw


def resolve(raw: Any) -> dict[str, Any]:
    """Validate a parameter mapping and fill it from its profile.

    Parameters
    ----------
    raw : mapping
        The parameter file's JSON object.

    Returns
    -------
    dict
        Every key of ``SPECS`` plus ``profile``, values as numbers.

    Raises
    ------
    ParamError
        Missing factor, unknown key, wrong type or value outside its range.
    """
    if not isinstance(raw, dict):
        raise ParamError("parameter file must hold a JSON object of key: value")
    profile = raw.get("profile", DEFAULT_PROFILE)
    if profile not in PROFILES:
        raise ParamError(f"profile = {profile!r} is unknown; allowed: {', '.join(sorted(PROFILES))}")
    unknown = sorted(set(raw) - set(SPECS) - {"profile"})
    if unknown:
        raise ParamError(f"unknown key {unknown[0]!r}; allowed keys: profile, {', '.join(SPECS)}")
    missing = [k for k in FACTORS if k not in raw]
    if missing:
        spec = FACTORS[missing[0]]
        raise ParamError(f"missing key {missing[0]!r} ({spec.doc}, allowed range {spec.interval()})")
    out: dict[str, Any] = {"profile": profile}
    for key, spec in SPECS.items():
        value = raw.get(key, PROFILES[profile].get(key))
        out[key] = _check(key, value, spec)
    _check_geometry(out)
    return out


def same_run(echo: Any, resolved: dict[str, Any]) -> bool:
    """True when a run folder's echoed parameters describe the run ``resolved`` asks for.

    Equal values on every key; a key the echo lacks counts as equal when ``resolved``
    holds its ``legacy`` value (the setting was added later and changes nothing there).
    """
    if not isinstance(echo, dict) or set(echo) - set(resolved):
        return False
    for key, value in resolved.items():
        if key in echo:
            if echo[key] != value:
                return False
        elif SPECS.get(key) is None or SPECS[key].legacy is None or SPECS[key].legacy != value:
            return False
    return True


# Settings that do not tell one profile from another: a run's seed, its size and the reduced
# heap's geometry (REDUCED_HEAP), and bookkeeping. Every other setting is physics.
NOT_PROFILE_PHYSICS = frozenset({"seed", "checkpoint_interval_s", "max_time_s"} | set(REDUCED_HEAP))
PROFILE_PHYSICS: tuple[str, ...] = tuple(k for k in SETTINGS if k not in NOT_PROFILE_PHYSICS)


def _equal(a: Any, b: Any) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


def profile_overrides(p: dict[str, Any]) -> dict[str, Any]:
    """The settings of resolved parameters ``p`` that differ from its named profile's (seed aside).

    A setting missing from ``p`` (an echo older than the setting) counts as its ``legacy``
    value; one without a legacy value is left out.
    """
    base = PROFILES.get(p.get("profile"), {})
    out = {}
    for key, spec in SETTINGS.items():
        value = p.get(key, spec.legacy)
        if key != "seed" and value is not None and key in base and not _equal(value, base[key]):
            out[key] = value
    return out


def effective_profile(p: dict[str, Any]) -> str:
    """The profile whose physics settings (:data:`PROFILE_PHYSICS`) equal those of ``p``, else ``"custom"``.

    ``p`` are resolved parameters (a run's echo); its named profile wins a tie. E.g. a
    ``fast`` run with ``mid``'s moduli is ``mid``; the reduced heap's geometry, ``n_grains``,
    ``seed`` and bookkeeping do not count. A setting missing from ``p`` counts as its
    ``legacy`` value (none: no profile matches).
    """
    values = {k: p.get(k, SETTINGS[k].legacy) for k in PROFILE_PHYSICS}
    named = p.get("profile")
    for name in sorted(PROFILES, key=lambda n: n != named):
        if all(values[k] is not None and _equal(values[k], PROFILES[name][k]) for k in PROFILE_PHYSICS):
            return name
    return "custom"


def _check(key: str, value: Any, spec: Spec) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError(f"{key} = {value!r} is not a number; allowed range {spec.interval()} {spec.unit}")
    if not math.isfinite(value) or not spec.contains(value):
        raise ParamError(f"{key} = {value!r} is outside the allowed range {spec.interval()} {spec.unit}")
    if spec.integer:
        if int(value) != value:
            raise ParamError(f"{key} = {value!r} must be an integer in {spec.interval()}")
        return int(value)
    return float(value)


def _check_geometry(p: dict[str, Any]) -> None:
    """Relations between settings that single ranges cannot express."""
    if p["grain_spheres"] % 2:
        spec = SETTINGS["grain_spheres"]
        raise ParamError(f"grain_spheres = {p['grain_spheres']} is not allowed; allowed values: even integers "
                         f"in {spec.interval()} (6, 8, ..., 64): an odd ring is not symmetric, so its extents "
                         f"and centre of mass would not be the grain's")
    if not p["grain_length"] >= p["grain_width"] >= p["grain_thickness"]:
        raise ParamError("grain sizes must satisfy grain_length >= grain_width >= grain_thickness")
    if p["funnel_top_diameter"] <= p["outlet_diameter"]:
        raise ParamError("funnel_top_diameter must be larger than outlet_diameter")
    if p["outlet_diameter"] < 2 * p["grain_length"]:
        raise ParamError(f"outlet_diameter = {p['outlet_diameter']} m must be at least two grain lengths")
