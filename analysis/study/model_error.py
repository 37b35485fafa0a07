"""The model-error study's repose runs: measured coefficients as inputs, before and after the extension.

``python -m analysis model-error run VARIANT [--heap full|reduced] [--results DIR] [--seeds K]
[--profile NAME] [--workers N] [--timeout S] [--set KEY=VALUE ...]`` runs the repose test at
one point, K seeds, through the study driver (resumable): ``DIR/model_error/<variant>/`` on
the paper's 50 mm chassis, ``DIR/model_error/reduced/<variant>/`` on the reduced heap of
the fidelity studies (``params.REDUCED_HEAP``: 20 mm chassis, 600 grains, about 1 % of the
cost of a full-size run), where many seeds are affordable but only the shifts between the
variants are compared.
``python -m analysis model-error summary [--results DIR] [--json]`` compares the variants.
``python -m analysis model-error derive [--spheres N] [--profile NAME] [--workers K]`` derives
the extension's inputs from the virtual bench tests (``analysis/study/extension.py``) and
writes ``DIR/model_error/extension.json``; ``python -m analysis model-error bench`` runs every
bench test on the measured and the extended model and writes ``DIR/model_error/bench.md``.

Variants:

* ``measured``: the paper's six-sphere grain with every contact coefficient at its
  measured value (``doe_tables/measured.csv``: static friction, rolling friction,
  restitution, quinoa-quinoa and quinoa-PLA; Poisson's ratios at Table 2's middle
  levels, as nobody measured them).  What a user gets who feeds the lab's numbers in.
* ``extended``: the extended model of ``DIR/model_error/extension.json`` -- an object
  with ``settings`` (params.py settings, e.g. ``{"grain_spheres": 12}``), ``factors``
  (the eight inputs A-H by parameter name, derived from the measurements by the virtual
  bench tests: ``model-error derive``) and ``source`` (how they were derived).  The measured angle is not used
  to build it: it is the held-out datum on which the gain is judged.
* ``shape_only``: the extension's grain (its ``settings``) with the measured coefficients,
  and ``inputs_only``: the extension's inputs on the paper's six-sphere grain.  With
  ``measured`` and ``extended`` they make a 2 x 2 design that splits the extension's shift
  into what the grain's shape and what the derived inputs do to the heap.

Summary (``DIR/model_error/summary.json``): per variant the angles [deg] (Eq. 1), their
mean, standard deviation and 95 % t interval, the error against the measured angle
(deg and %), and the gain: the change in absolute error with a Welch 95 % interval of
the difference of the means and, under ``pooled``, Student's equal-variance one (which a
single run of one variant beside two of the other already allows; ``gain_provisional``
holds the point values and that interval while a variant has fewer than 2 runs);
``shifts``: every other variant's mean against ``measured``'s, each with its Welch interval;
``parts``, with all four variants at 2+ runs: the 2 x 2's OLS fit ``angle ~ shape * inputs``
(0/1 codes, pooled error), whose ``shape`` term is the
grain's effect at the measured inputs, ``inputs`` the derived inputs' effect on the
six-sphere grain and ``shape:inputs`` how far the two together differ from their sum.
Under ``reduced`` the same for the reduced heap, without errors (the measured angle
belongs to the 50 mm chassis): the shifts alone.  Each variant's ``grain`` (extents,
sphericity, mass of the clump, from its first finished run) and ``measured_grain`` (the
same quantities from the measured data) compare the grain itself.
"""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import statsmodels.formula.api as smf
from scipy import stats

from analysis import contract
from analysis.errors import InputError
from analysis.fileio import atomic_write
from analysis.layout import MODEL_ERROR, MODEL_ERROR_SUMMARY, RESPONSES
from analysis.measured import load_measured, lookup
from analysis.paths import MEASURED_CSV
from analysis.stats import designs
from analysis.study import driver
from analysis.study.config import ModelErrorRunConfig, ModelErrorSummaryConfig
from analysis.tables import jsonable, read_table, require_columns


VARIANTS = ("measured", "extended", "shape_only", "inputs_only")
HEAPS = ("full", "reduced")
BASE_SEED = 20241213


def folder(results: Path) -> Path:
    """``results/model_error``."""
    return results / MODEL_ERROR


def variant_folder(results: Path, variant: str, heap: str = "full") -> Path:
    """Driver folder of one variant's runs on one heap."""
    if heap not in HEAPS:
        raise InputError(f"`heap`: {heap!r}; allowed: {', '.join(HEAPS)}")
    return folder(results) / variant if heap == "full" else folder(results) / "reduced" / variant


def measured_factors(measured_csv: Path = MEASURED_CSV) -> dict[str, float]:
    """The eight inputs A-H from the measurements (Poisson's ratios, not measured, at Table 2's middle).

    Which measurement is which factor: :data:`analysis.contract.MEASURED_OF`.
    """
    return {**contract.middle_levels(), **contract.measured_coefficients(measured_csv)}


def variant_inputs(variant: str, results: Path, measured_csv: Path = MEASURED_CSV) -> tuple[dict[str, float], dict[str, Any], str]:
    """(factors by name, settings, source) of a variant."""
    measured = "measured coefficients (doe_tables/measured.csv)"
    if variant == "measured":
        return measured_factors(measured_csv), {}, measured
    if variant not in VARIANTS:
        raise InputError(f"variant: {variant!r}; allowed: {', '.join(VARIANTS)}")
    path = folder(results) / "extension.json"
    if not path.exists():
        raise InputError(f"{path} does not exist: the extended variant needs the extension's inputs "
                         "(settings, factors, source)")
    ext = json.loads(path.read_text(encoding="utf-8"))
    for key in ("settings", "factors", "source"):
        if key not in ext:
            raise InputError(f"{path}: missing key {key!r}")
    factors = contract.factors()
    missing = [n for n in factors["name"] if n not in ext["factors"]]
    if missing:
        raise InputError(f"{path}: factors lack {', '.join(missing)}")
    derived = {k: float(v) for k, v in ext["factors"].items()}
    if variant == "shape_only":
        return measured_factors(measured_csv), dict(ext["settings"]), f"{measured} on the extension's grain"
    if variant == "inputs_only":
        return derived, {}, "the extension's inputs (model_error/extension.json) on the paper's six-sphere grain"
    return derived, dict(ext["settings"]), str(ext["source"])


def design(point: dict[str, float], seeds: int) -> pd.DataFrame:
    """K repeats at one point (every factor set), each its own seed."""
    factors = contract.factors()
    by_symbol = {sym: point[row["name"]] for sym, row in factors.iterrows()}
    return designs.verification(factors, by_symbol, n_repeats=seeds, base_seed=BASE_SEED)


def run_variant(config: ModelErrorRunConfig) -> int:
    """``model-error run``: run (or resume) one variant; 0 when every run finished."""
    variant = config.variant
    point, settings, source = variant_inputs(variant, config.results, config.measured)
    if config.heap == "reduced":
        settings = {**settings, **contract.REDUCED_HEAP}
    options = dataclasses.replace(config.run, overrides={**settings, **config.run.overrides})
    out = variant_folder(config.results, variant, config.heap)
    out.mkdir(parents=True, exist_ok=True)
    table = design(point, config.seeds)
    table["run_id"] = [f"{variant}_{i + 1:02d}" for i in range(len(table))]
    table.to_csv(out / "design.csv", index=False, float_format="%.10g")
    atomic_write(out / "variant.json", json.dumps({"variant": variant, "heap": config.heap, "source": source,
                                                   "factors": point, "settings": options.overrides,
                                                   "profile": options.profile}, indent=1))
    label = f"model_error/{variant}" if config.heap == "full" else f"model_error/reduced/{variant}"
    result = driver.run_design(out / "design.csv", out, options, label=label)
    print(driver.summary(result, label))
    return 1 if result.failed else 0


def describe(angles: np.ndarray, target: float | None) -> dict[str, Any]:
    """Mean, sd, 95 % interval and (if ``target`` is given) error against it of one variant's angles."""
    n = len(angles)
    mean = float(np.mean(angles))
    sd = float(np.std(angles, ddof=1)) if n > 1 else float("nan")
    half = float(stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)) if n > 1 else float("nan")
    out = {"n": n, "angles_deg": [float(a) for a in angles], "mean_deg": mean, "sd_deg": sd,
           "ci95_deg": [mean - half, mean + half]}
    if target is not None:
        out |= {"error_deg": mean - target, "error_pct": 100.0 * (mean - target) / target}
    return out


# the columns of a variant's responses.csv that the summary reads
SUMMARY_COLUMNS = ("run_id", "status", "angle_height_deg", "angle_profile_deg", "wall_time_s")


def compare(results: Path, heap: str, target: float | None) -> dict[str, Any]:
    """One heap's variants, their shifts against ``measured`` (2+ finished runs each) and the gain.

    The gain (``measured`` to ``extended``) holds the errors against ``target`` unless it is None.
    """
    out: dict[str, Any] = {"variants": {}}
    samples, flanks = {}, {}
    for variant in VARIANTS:
        d = variant_folder(results, variant, heap)
        if not (d / RESPONSES).exists():
            continue
        r = read_table(d / RESPONSES)
        require_columns(r, SUMMARY_COLUMNS)
        ok = r[r["status"] == "ok"]
        if ok.empty:
            continue
        a = ok["angle_height_deg"].to_numpy(float)
        samples[variant] = a
        f = ok["angle_profile_deg"].to_numpy(float)
        flanks[variant] = f[np.isfinite(f)]
        info = json.loads((d / "variant.json").read_text())
        out["variants"][variant] = {**describe(a, target), "source": info["source"], "settings": info["settings"],
                                    "factors": info["factors"], "profile": info["profile"],
                                    "wall_time_s_median": float(ok["wall_time_s"].median()),
                                    "flanks": describe(flanks[variant], None) if len(flanks[variant]) else None}
        grain = grain_of(d / str(ok["run_id"].iloc[0]))
        if grain:
            out["variants"][variant]["grain"] = grain
    base = samples.get("measured")
    if base is not None and len(base) >= 2:
        out["shifts"] = {v: welch_shift(base, b) for v, b in samples.items() if v != "measured" and len(b) >= 2}
    a, b = samples.get("measured"), samples.get("extended")
    if a is not None and b is not None:
        errors: dict[str, Any] = {}
        if target is not None:
            before, after = abs(float(a.mean()) - target), abs(float(b.mean()) - target)
            errors = {"abs_error_before_deg": before, "abs_error_after_deg": after,
                      "abs_error_reduction_deg": before - after}
        pooled = {"pooled": pooled_shift(a, b)} if len(a) + len(b) >= 3 else {}
        if "extended" in out.get("shifts", {}):
            out["gain"] = {**errors, **out["shifts"]["extended"], **pooled,
                           "flanks": flank_shift(flanks["measured"], flanks["extended"])}
        elif errors:
            # a point value while a variant has a single run: no Welch interval can be formed yet
            out["gain_provisional"] = {"n_measured": len(a), "n_extended": len(b), **errors,
                                       "mean_shift_deg": float(b.mean() - a.mean()), **pooled}
    parts = split_parts(samples)
    if parts:
        out["parts"] = parts
    return out


def flank_shift(a: np.ndarray, b: np.ndarray) -> dict[str, Any] | None:
    """The shift of the flanks' line-fit angle (``angle_profile_deg``), Welch and pooled; None under 2 runs each.

    The paper's angle is Eq. (1), from the heap's height; the flanks' fit is a second
    reading of the same heaps, so a gain that holds in one reading and not the other is
    shown beside it rather than hidden.
    """
    if len(a) < 2 or len(b) < 2:
        return None
    return {**welch_shift(a, b), "pooled": pooled_shift(a, b)}


# variant -> (shape, inputs) codes of the 2 x 2: 1 = the extension's side
PARTS = {"measured": (0, 0), "shape_only": (1, 0), "inputs_only": (0, 1), "extended": (1, 1)}


def split_parts(samples: dict[str, np.ndarray]) -> dict[str, Any] | None:
    """The 2 x 2 fit ``angle ~ shape * inputs`` over the four variants, None unless each has 2+ runs."""
    if not all(len(samples.get(v, ())) >= 2 for v in PARTS):
        return None
    d = pd.DataFrame([{"angle": a, "shape": PARTS[v][0], "inputs": PARTS[v][1]}
                      for v in PARTS for a in samples[v]])
    fit = smf.ols("angle ~ shape * inputs", data=d).fit()
    ci = fit.conf_int(0.05)
    terms = {t: {"effect_deg": float(fit.params[t]), "ci95_deg": [float(ci.loc[t, 0]), float(ci.loc[t, 1])],
                 "p_value": float(fit.pvalues[t])} for t in ("shape", "inputs", "shape:inputs")}
    return {"terms": terms, "residual_sd_deg": float(np.sqrt(fit.scale)), "df_resid": int(fit.df_resid)}


# summary key -> quantity in measured.csv; the thousand-kernel weight [g] is one grain's mass [mg]
MEASURED_GRAIN = {"length_mm": "grain_length", "width_mm": "grain_width", "thickness_mm": "grain_thickness",
                  "sphericity": "sphericity", "mass_mg": "thousand_kernel_weight"}


def grain_of(run: Path) -> dict[str, float] | None:
    """The model grain of one finished run (its ``result.json``), None if the run has no grain record.

    Returns
    -------
    dict or None
        ``length_mm``, ``width_mm``, ``thickness_mm`` (the clump's extents, largest first),
        ``sphericity`` ((L W T)^(1/3) / L, the formula that gives the paper's 0.85 from its
        dimensions) and ``mass_mg`` (one grain).
    """
    path = run / "result.json"
    if not path.is_file():
        return None
    r = json.loads(path.read_text(encoding="utf-8"))
    extents, mass = r.get("grain_extents_mm"), r.get("grain_mass_kg")
    if not extents or len(extents) != 3 or mass is None:
        return None
    length, width, thickness = sorted((float(x) for x in extents), reverse=True)
    return {"length_mm": length, "width_mm": width, "thickness_mm": thickness,
            "sphericity": (length * width * thickness) ** (1 / 3) / length, "mass_mg": float(mass) * 1e6}


def measured_grain(measured: pd.DataFrame) -> dict[str, float]:
    """The measured grain (a :func:`load_measured` table) in :func:`grain_of`'s keys; quantities it lacks are left out."""
    out = {}
    for key, quantity in MEASURED_GRAIN.items():
        try:
            out[key] = lookup(measured, quantity)
        except InputError:
            continue
    return out


def welch_shift(a: np.ndarray, b: np.ndarray) -> dict[str, Any]:
    """Mean of ``b`` minus mean of ``a`` [deg] with its Welch 95 % interval and p-value."""
    welch = stats.ttest_ind(b, a, equal_var=False)
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    dof = (va + vb) ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    half = float(stats.t.ppf(0.975, dof) * math.sqrt(va + vb))
    diff = float(b.mean() - a.mean())
    return {"mean_shift_deg": diff, "mean_shift_ci95_deg": [diff - half, diff + half],
            "welch_p": float(welch.pvalue)}


def pooled_shift(a: np.ndarray, b: np.ndarray) -> dict[str, Any]:
    """Mean of ``b`` minus mean of ``a`` [deg] with Student's equal-variance 95 % interval.

    The run-to-run variance is pooled over both samples, so a sample of one run still
    counts (it adds no degree of freedom) and a pair of runs beside it gives an interval.
    That rests on equal spreads; on the reduced heap the four variants' sds lay within
    1.06-1.21 deg over 12 runs each. Needs ``len(a) + len(b) >= 3`` and one run in each.

    Returns
    -------
    dict
        ``mean_shift_deg``, ``mean_shift_ci95_deg``, ``sd_deg`` (the pooled sd),
        ``df`` (``len(a) + len(b) - 2``) and ``p`` (two-sided, shift 0).
    """
    na, nb = len(a), len(b)
    df = na + nb - 2
    if na < 1 or nb < 1 or df < 1:
        raise ValueError(f"pooled shift needs a run in each sample and 3 in all, got {na} and {nb}")
    ss = float(((a - a.mean()) ** 2).sum() + ((b - b.mean()) ** 2).sum())
    sd = math.sqrt(ss / df)
    se = sd * math.sqrt(1 / na + 1 / nb)
    diff = float(b.mean() - a.mean())
    half = float(stats.t.ppf(0.975, df) * se)
    p = float(2 * stats.t.sf(abs(diff) / se, df)) if se > 0 else (1.0 if diff == 0 else 0.0)
    return {"mean_shift_deg": diff, "mean_shift_ci95_deg": [diff - half, diff + half], "sd_deg": sd,
            "df": df, "p": p}


def summarize(results: Path, target: float, measured: pd.DataFrame | None = None) -> dict[str, Any]:
    """The variants' angles against the measured angle, shifts and gain; the reduced heap's shifts.

    ``measured_grain`` holds the measured grain (from ``measured``, a :func:`load_measured`
    table; default ``doe_tables/measured.csv``) beside which each variant's ``grain`` is shown.
    """
    if measured is None:
        measured = load_measured(MEASURED_CSV)
    out: dict[str, Any] = {"target_deg": target, "measured_grain": measured_grain(measured),
                           **compare(results, "full", target)}
    reduced = compare(results, "reduced", None)
    if reduced["variants"]:
        out["reduced"] = {"settings": contract.REDUCED_HEAP, **reduced}
    return out


def _spread(variant: dict[str, Any]) -> str:
    """A variant's run-to-run sd [deg] as text; '–' for a single run."""
    sd = variant["sd_deg"]
    return f"{sd:.2f}" if math.isfinite(sd) else "–"


def _pooled_words(pooled: dict[str, Any]) -> str:
    """A :func:`pooled_shift` result in words."""
    lo, hi = pooled["mean_shift_ci95_deg"]
    return (f"pooled variance (sd {pooled['sd_deg']:.2f} deg, {pooled['df']} df): shift "
            f"{pooled['mean_shift_deg']:+.2f} deg, 95 % CI [{lo:+.2f}, {hi:+.2f}], p = {pooled['p']:.3g}")


def _shift(gain: dict[str, Any]) -> str:
    """The extended-minus-measured shift of the mean angle, with its Welch interval, in words."""
    lo, hi = gain["mean_shift_ci95_deg"]
    return (f"shift {gain['mean_shift_deg']:+.2f} deg, 95 % CI [{lo:+.2f}, {hi:+.2f}], "
            f"Welch p = {gain['welch_p']:.3g}")


def summary_lines(s: dict[str, Any], results: Path) -> list[str]:
    """A :func:`summarize` result as the lines ``model-error summary`` prints."""
    lines = []
    if not s["variants"] and not s.get("reduced"):
        lines.append(f"no variant has finished runs under {folder(results)} "
                     "(python -m analysis model-error run VARIANT first)")
    for name, v in s["variants"].items():
        lines.append(f"{name:9s} angle {v['mean_deg']:.2f} ± {_spread(v)} deg (n = {v['n']}), "
                     f"error {v['error_deg']:+.2f} deg ({v['error_pct']:+.1f} %)")
    if "gain" in s:
        g = s["gain"]
        lines.append(f"gain: |error| {g['abs_error_before_deg']:.2f} -> {g['abs_error_after_deg']:.2f} deg")
    elif "gain_provisional" in s:
        g = s["gain_provisional"]
        lines.append(f"gain so far ({g['n_measured']} and {g['n_extended']} runs, no Welch interval before 2 each): "
                     f"|error| {g['abs_error_before_deg']:.2f} -> {g['abs_error_after_deg']:.2f} deg, "
                     f"shift {g['mean_shift_deg']:+.2f} deg")
    pooled = (s.get("gain") or s.get("gain_provisional") or {}).get("pooled")
    if pooled:
        lines.append(f"gain, {_pooled_words(pooled)}")
    flank = (s.get("gain") or {}).get("flanks")
    if flank:
        lines.append(f"flanks' line fit: {_shift(flank)}; {_pooled_words(flank['pooled'])}")
    for name, g in s.get("shifts", {}).items():
        lines.append(f"{name} against measured: {_shift(g)}")
    reduced = s.get("reduced", {})
    for name, v in reduced.get("variants", {}).items():
        lines.append(f"reduced heap: {name:11s} angle {v['mean_deg']:.2f} ± {_spread(v)} deg (n = {v['n']})")
    for name, g in reduced.get("shifts", {}).items():
        lines.append(f"reduced heap: {name} against measured: {_shift(g)}")
    for heap, where in ((s, ""), (reduced, "reduced heap: ")):
        for term, t in heap.get("parts", {}).get("terms", {}).items():
            lines.append(f"{where}2 x 2 term {term}: {t['effect_deg']:+.2f} deg, 95 % CI [{t['ci95_deg'][0]:+.2f}, "
                         f"{t['ci95_deg'][1]:+.2f}], p = {t['p_value']:.3g}")
    return lines


def summary_main(config: ModelErrorSummaryConfig) -> int:
    """``model-error summary``: write ``model_error/summary.json`` and print it (as JSON with ``as_json``)."""
    measured = load_measured(config.measured)
    s = summarize(config.results, lookup(measured, "repose_angle"), measured)
    path = folder(config.results) / MODEL_ERROR_SUMMARY
    path.parent.mkdir(parents=True, exist_ok=True)
    # strict JSON: the sd and interval of a single run are null, not NaN
    text = json.dumps(jsonable(s), indent=1, allow_nan=False)
    atomic_write(path, text)
    if config.as_json:
        print(text)
        return 0
    for line in summary_lines(s, config.results):
        print(line)
    return 0
