"""Section "Model error": what the simulation gets wrong, the cause, the extension and its gain."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.layout import MODEL_ERROR, MODEL_ERROR_SUMMARY, RESPONSES
from analysis.report.markdown import fmt, include_markdown, interval, md_table, not_run, num, shown_path

__all__ = ["GRAIN_ROWS", "model_error_section"]


def _variant_table(variants: dict[str, Any], target: float | None) -> list[str]:
    """Markdown table of the model-error variants' angles (errors only against a target), then their inputs."""
    rows = []
    for name, v in variants.items():
        row = {"variant": name, "runs": v.get("n"), "profile": v.get("profile"),
               "simulated mean [°]": fmt(v.get("mean_deg"), ".2f"), "sd [°]": fmt(v.get("sd_deg"), ".2f"),
               "95 % CI of the mean": interval(v.get("ci95_deg"))}
        if target is not None:
            row |= {"measured [°]": fmt(target, ".2f"), "error [°]": fmt(v.get("error_deg"), "+.2f"),
                    "error [%]": fmt(v.get("error_pct"), "+.1f")}
        rows.append(row | {"wall median [s]": fmt(v.get("wall_time_s_median"), ".0f")})
    lines = [md_table(pd.DataFrame(rows)), ""]
    for name, v in variants.items():
        settings = v.get("settings") or {}
        inputs = ", ".join(f"{k} = {x:.4g}" if num(x) is not None else f"{k} = {x}"
                           for k, x in (v.get("factors") or {}).items())
        lines.append(f"- `{name}`: {v.get('source', '')}; settings "
                     + (", ".join(f"{k} = {x}" for k, x in settings.items()) or "those of the profile")
                     + (f"; inputs {inputs}" if inputs else "") + ".")
    return lines


GRAIN_ROWS = (("length_mm", "length [mm]", ".3f"), ("width_mm", "width [mm]", ".3f"),
              ("thickness_mm", "thickness [mm]", ".3f"), ("sphericity", "sphericity (L W T)^(1/3)/L [-]", ".3f"),
              ("mass_mg", "mass of one grain [mg] (measured: thousand-kernel weight / 1000)", ".3f"))


def _grain_table(measured: dict[str, Any], grains: dict[str, dict[str, Any]]) -> list[str]:
    """The grain itself, measured against each variant's clump (error in % of the measured value), or nothing."""
    if not grains:
        return []
    rows = []
    for key, label, spec in GRAIN_ROWS:
        m = num(measured.get(key))
        row: dict[str, Any] = {"quantity": label, "measured": fmt(m, spec)}
        for name, g in grains.items():
            x = num(g.get(key))
            err = f" ({100 * (x - m) / m:+.1f} %)" if x is not None and m else ""
            row[f"`{name}`"] = (fmt(x, spec) or "–") + err
        rows.append(row)
    return ["", "The grain itself, measured against each variant's clump (`grain` in `model_error/summary.json`, "
                "from each variant's first finished run; in brackets the error against the measured value):", "",
            md_table(pd.DataFrame(rows))]


def _parts_table(parts: dict[str, Any] | None) -> list[str]:
    """The 2 x 2 fit of the model-error variants (``angle ~ shape * inputs``) as a table, or nothing."""
    if not parts or not parts.get("terms"):
        return []
    meaning = {"shape": "the extension's grain, at the measured inputs",
               "inputs": "the derived inputs, on the six-sphere grain",
               "shape:inputs": "both together beyond the sum of the two"}
    rows = [{"term": t, "meaning": meaning.get(t, t), "effect [°]": fmt(x.get("effect_deg"), "+.2f"),
             "95 % CI": interval(x.get("ci95_deg"), "+.2f"), "p": fmt(x.get("p_value"), ".3g")}
            for t, x in parts["terms"].items()]
    return ["", f"The 2 × 2 of grain and inputs (OLS `angle ~ shape * inputs`, 0/1 codes, pooled error: residual "
                f"sd {fmt(parts.get('residual_sd_deg'), '.2f')}°, {parts.get('df_resid')} degrees of freedom):", "",
            md_table(pd.DataFrame(rows))]


def _part_shifts(shifts: dict[str, Any], prefix: str) -> list[str]:
    """One line per variant's shift against ``measured``; with the 2 x 2 parts, what each part does."""
    what = {"extended": "the whole extension (grain and inputs)", "shape_only": "the grain's shape alone",
            "inputs_only": "the derived inputs alone"}
    lines = [f"- {prefix}`{name}` against `measured`, {what.get(name, name)}: {_shift_text(g)}."
             for name, g in shifts.items()]
    return ["", *lines] if lines else []


def _error_change(gain: dict[str, Any]) -> str:
    """'|error| x° → y° (reduction z°)' of a model-error gain."""
    return (f"|error| {fmt(gain.get('abs_error_before_deg'), '.2f')}° → "
            f"{fmt(gain.get('abs_error_after_deg'), '.2f')}° "
            f"(reduction {fmt(gain.get('abs_error_reduction_deg'), '+.2f')}°)")


def _verdict(ci: list[Any]) -> str:
    """Whether a shift's 95 % interval contains 0, as a clause ('' if the interval is missing)."""
    lo, hi = num(ci[0]), num(ci[1])
    if lo is None or hi is None:
        return ""
    return "; the interval contains 0: no shift shown at these seeds" if lo <= 0 <= hi else "; the interval excludes 0"


def _shift_text(gain: dict[str, Any]) -> str:
    """'mean shift +x°, Welch 95 % CI [..], p = ..' and whether the interval excludes 0."""
    ci = gain.get("mean_shift_ci95_deg") or [None, None]
    return (f"mean shift {fmt(gain.get('mean_shift_deg'), '+.2f')}°, Welch 95 % CI {interval(ci, '+.2f')}, "
            f"p = {fmt(gain.get('welch_p'), '.3g')}{_verdict(ci)}")


def _pooled_text(gain: dict[str, Any]) -> str:
    """The gain's equal-variance interval as a sentence, or '' without one."""
    pooled = gain.get("pooled")
    if not pooled:
        return ""
    ci = pooled.get("mean_shift_ci95_deg") or [None, None]
    df = pooled.get("df")
    return (f" With the run-to-run variance pooled over both variants (equal spreads assumed; sd "
            f"{fmt(pooled.get('sd_deg'), '.2f')}°, {df} degree{'' if df == 1 else 's'} of freedom), the shift's "
            f"95 % CI is {interval(ci, '+.2f')}, p = {fmt(pooled.get('p'), '.3g')}{_verdict(ci)}.")


def model_error_section(results: Path) -> list[str]:
    """Section "Model error": measured against simulated per variant, the gain, the bench tests and the cause.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines from ``model_error/summary.json`` (a table per variant: runs,
        mean, sd, 95 % interval, error against the measured angle; each variant's inputs;
        the gain with its Welch and pooled-variance intervals, the same for the flanks'
        line-fit angle; every variant's shift and the
        2 x 2 fit; the same for the reduced heap if run, without errors; the grain's extents,
        sphericity and mass beside the measured ones), then ``model_error/bench.md`` and
        ``model_error/cause.md`` included if present.
    """
    r = shown_path(results)
    folder = results / MODEL_ERROR
    path = folder / MODEL_ERROR_SUMMARY
    lines: list[str] = []
    # Runs made before the apex reading have no angle_top5_deg column in their responses.
    measured = folder / "measured" / RESPONSES
    if measured.is_file() and "angle_top5_deg" not in measured.read_text(encoding="utf-8").splitlines()[0]:
        lines += ["**Old rolling model.** These runs were made on the study's first rolling model: rolling "
                  "spring k_r = 2.25 k_n (μ_r R*)², cap arm the member radius, Eq. (1) at the median of the five "
                  "highest grains. They describe that model; their rerun under today's is separate work.", ""]
    if not path.is_file():
        lines.append(not_run(f".venv/bin/python -m analysis model-error summary --results {r}",
                             "Measured against simulated: ")
                     + f" (after `.venv/bin/python -m analysis model-error run measured --results {r}` and "
                       "`... run extended`)")
    else:
        s = json.loads(path.read_text(encoding="utf-8"))
        target = num(s.get("target_deg"))
        variants = s.get("variants", {})
        if not variants:
            lines.append(not_run(f".venv/bin/python -m analysis model-error run measured --results {r}",
                                 "Measured against simulated: no variant has finished runs; "))
        else:
            lines += ["The measured repose angle against the simulated one (`model_error/summary.json`, "
                      "`python -m analysis model-error summary`; Eq. 1, one run per seed; error = simulated mean "
                      "minus measured):", "", *_variant_table(variants, target), ""]
        g = s.get("gain")
        if g:
            lines.append(f"Gain of the extension: {_error_change(g)}; {_shift_text(g)}.{_pooled_text(g)}")
            if g.get("flanks"):
                f = g["flanks"]
                lines += ["", f"The same heaps read by the line fitted to their flanks (the profile angle, not "
                              f"the paper's Eq. 1): {_shift_text(f)}.{_pooled_text(f)}"]
        elif s.get("gain_provisional"):
            p = s["gain_provisional"]
            lines.append(f"Gain of the extension so far, a point value from {p.get('n_measured')} `measured` and "
                         f"{p.get('n_extended')} `extended` finished runs (no Welch interval before both have at least 2): "
                         f"{_error_change(p)}, mean shift {fmt(p.get('mean_shift_deg'), '+.2f')}°."
                         f"{_pooled_text(p)}")
        elif variants:
            lines.append("Gain of the extension: needs both variants (measured, extended) with at least 2 "
                         "finished runs each.")
        # the gain line above already gives the whole extension's shift
        lines += _part_shifts({k: x for k, x in (s.get("shifts") or {}).items() if not (g and k == "extended")}, "")
        lines += _parts_table(s.get("parts"))
        reduced = s.get("reduced") or {}
        if reduced.get("variants"):
            geometry = ", ".join(f"{k} = {x}" for k, x in (reduced.get("settings") or {}).items())
            lines += ["", f"The same comparison on the reduced heap ({geometry}; `model-error run VARIANT --heap "
                      "reduced`), where more seeds are affordable. Its angle is not that of the 50 mm chassis, so "
                      "it has no error against the measured angle: only the shift between the variants is "
                      "compared (that it carries over to the 50 mm heap is an assumption the full-size runs "
                      "above check):", "", *_variant_table(reduced["variants"], None), ""]
            lines += _part_shifts(reduced.get("shifts") or {}, "Reduced heap: ")
            lines += _parts_table(reduced.get("parts"))
        grains: dict[str, dict[str, Any]] = {}
        for heap in (variants, reduced.get("variants") or {}):
            for name, v in heap.items():
                if v.get("grain") and name not in grains:
                    grains[name] = v["grain"]
        lines += _grain_table(s.get("measured_grain") or {}, grains)
    for name, what in (("bench.md", "The bench tests before and after the extension"),
                       ("cause.md", "The cause, and its evidence")):
        f = folder / name
        lines.append("")
        if f.is_file():
            lines += [f"{what} ([`model_error/{name}`](model_error/{name}), included as written):", "",
                      *include_markdown(f)]
        else:
            lines.append(f"{what}: not written yet (`{r}/model_error/{name}`).")
    return lines
