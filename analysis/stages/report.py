"""Stage 5: ``<results>/report.md``, written from the stage files only.

``python -m analysis stage report [--results DIR]``

For each stage that has run: the design with its responses (the analogues of the
paper's Tables 3, 5, 6), the screening and ANOVA tables (Tables 4, 7, 8), the regression
equation in actual units, the calibrated parameters beside the paper's (0.26, 0.38,
0.08) and the measured coefficients (``doe_tables/measured.csv``), the verification,
every figure, the run costs, every decision with its reason and override, and a list of
where this study differs from the paper and what that means. Stages not run yet are
named as such. The paper's numbers below are transcribed from its tables and text
(``tests/data/`` and ``analysis/PAPER_CHECK.md`` check them).

After them, three sections from the side studies, each from its files under the results
folder only, and each naming the command that makes a missing file ("not run yet: ..."):

* *Speed*: ``fidelity/fidelity.csv`` (``benchmarks/fidelity.py``), one table per study
  with its largest paired difference, and ``speed/profiles.json``
  (``benchmarks/bench_profiles.py --json``), the fast profile's figures against the
  paper profile's with their ratio.
* *Fewer runs*: ``calibrate/calibration.json`` (``python -m analysis calibrate``) beside
  the chain's own runs and verification, and ``calibration_benchmark/fake_benchmark.md``
  (``benchmarks/bench_calibrate.py``) included.
* *Model error*: ``model_error/summary.json`` (``python -m analysis model-error
  summary``), and ``model_error/bench.md`` and ``model_error/cause.md`` (hand-written)
  included as they are, their headings moved two levels down.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from analysis import contract
from analysis.measured import load_measured, lookup
from analysis.paths import ROOT
from analysis.study import fidelity
from analysis.study.stages.common import RESPONSE, STAGES, add_common, measured_angle, stage_dir, write_text

PAPER, MEASURED_OF = contract.PAPER, contract.MEASURED_OF  # the paper's reference values


def md_table(df: pd.DataFrame, digits: int = 4) -> str:
    """A GitHub markdown table; numbers to ``digits`` significant digits, missing values as –."""
    def cell(v: Any) -> str:
        if v is None or (isinstance(v, float) and math.isnan(v)):
            return "–"
        if isinstance(v, (float, np.floating)):
            return f"{v:.{digits}g}"
        return str(v).replace("|", "\\|")

    head = "| " + " | ".join(map(str, df.columns)) + " |"
    rule = "|" + "|".join("---" for _ in df.columns) + "|"
    body = ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join([head, rule, *body])


def _load(path: Path) -> Any:
    """JSON or CSV of a stage, ``None`` if that stage has not written it."""
    if not path.is_file():
        return None
    return pd.read_csv(path) if path.suffix == ".csv" else json.loads(path.read_text(encoding="utf-8"))


def load_study(results: Path) -> dict[str, dict[str, Any]]:
    """Every stage's files: responses, stage.json, decisions and its analysis JSON."""
    analysis_file = {"pb": "screening.json", "steepest": "steepest.json", "bbd": "rsm.json", "verify": "verify.json"}
    out = {}
    for st in STAGES:
        d = stage_dir(results, st)
        out[st] = {"dir": d, "responses": _load(d / "responses.csv"), "stage": _load(d / "stage.json"),
                   "decisions": _load(d / "decisions.json") or {}, "analysis": _load(d / analysis_file[st]),
                   "figures": sorted((d / "figures").glob("*.png"))}
    return out


def _fmt_value(v: Any) -> str:
    if isinstance(v, dict):
        return ", ".join(f"{k} = {x:.4g}" if isinstance(x, float) else f"{k} = {x}" for k, x in v.items())
    if isinstance(v, list):
        return ", ".join(map(str, v))
    return str(v)


def decisions_section(study: dict) -> list[str]:
    rows = []
    for st in STAGES:
        for name, d in study[st]["decisions"].items():
            rows.append({"stage": st, "decision": name.replace("_", " "), "value": _fmt_value(d["value"]),
                         "how": "automatic" if d["automatic"] else "given", "why": d["reason"],
                         "to override": f"`{d['override']}`"})
    if not rows:
        return ["No decision taken yet."]
    return ["Every choice the chain made, with its reason; each can be overridden with the flag shown "
            "(`run_all.sh --help`).", "", md_table(pd.DataFrame(rows))]


def _run_table(resp: pd.DataFrame, columns: Sequence[str]) -> pd.DataFrame:
    cols = [c for c in columns if c in resp.columns]
    out = resp[cols + [RESPONSE, "angle_profile_deg", "status", "wall_time_s"]].copy()
    return out.rename(columns={RESPONSE: "angle Eq.1 [°]", "angle_profile_deg": "angle profile [°]",
                               "wall_time_s": "wall time [s]"})


def figures_md(study_stage: dict, results: Path) -> list[str]:
    return [f"![{p.stem}]({p.relative_to(results).as_posix()})" for p in study_stage["figures"]]


def pb_section(s: dict, factors: pd.DataFrame, results: Path) -> list[str]:
    resp, scr = s["responses"], s["analysis"]
    if resp is None or scr is None:
        return [stage_not_run("pb", results)]
    coded = [c for c in resp.columns if c in factors.index or c in ("J", "K", "L")]
    lines = ["Design and responses (analogue of Table 3; coded levels, −1/+1 = the factors table's low/high, "
             "J–L dummies):", "", md_table(_run_table(resp, ["run_id", *coded, "seed"])), ""]
    eff = pd.DataFrame(scr["effects"]).T
    tab = pd.DataFrame({
        "factor": eff.index, "parameter": [factors.at[x, "name"] for x in eff.index],
        "effect [°]": eff["effect"].astype(float), "sum of squares": eff["sum_sq"].astype(float),
        "contribution [%]": eff["contribution_pct"].astype(float), "p": eff["p_value"].astype(float),
        "rank": eff["rank"].astype(int),
        "paper effect [°]": [PAPER["effect"].get(x) for x in eff.index],
        "paper contribution [%]": [PAPER["contribution_pct"].get(x) for x in eff.index],
    }).sort_values("rank")
    c = scr["curvature"]
    lines += [f"Effects (analogue of Table 4; error from the dummies {', '.join(scr['dummy_columns'])} and "
              f"pure error, {scr['error']['df']} df; {scr['significance_basis']}):", "", md_table(tab), "",
              f"Significant at α = {scr['alpha']:g}: {', '.join(scr['significant']) or 'none'} "
              f"(Lenth's method: {', '.join(scr['lenth']['significant']) or 'none'}; paper: "
              f"{', '.join(PAPER['significant'])}).", ""]
    if c["n_centre"]:
        lines += [f"Curvature: centre {c['centre_mean']:.3f}° vs factorial mean {c['factorial_mean']:.3f}°, "
                  f"p = {c['p_value']:.3g}.", ""]
    return lines + figures_md(s, results)


def steepest_section(s: dict, results: Path) -> list[str]:
    resp, st = s["responses"], s["analysis"]
    if resp is None or st is None:
        return [stage_not_run("steepest", results)]
    tab = _run_table(resp, ["run_id", "step", *st["parameters"]])
    rel = st["relative_error_pct"]
    tab.insert(len(st["parameters"]) + 3, "relative error [%]", [rel.get(str(k)) for k in resp["step"]])
    return ["Path and responses (analogue of Table 5; the other factors at their middle level):", "",
            md_table(tab), "", f"Best step: {st['best_step']} (paper: step {PAPER['best_step']}, "
            + ", ".join(f"{k} = {v}" for k, v in PAPER["best_step_point"].items()) + ").", "",
            *figures_md(s, results)]


def _anova_table(model: dict) -> pd.DataFrame:
    summ = model["anova_summary"]
    sources = [("Model", summ["model"]), *model["anova"].items(), ("Residual", summ["residual"]),
               ("Lack of fit", summ["lack_of_fit"]), ("Pure error", summ["pure_error"]), ("Total", summ["total"])]
    return pd.DataFrame([{"source": name, "sum of squares": a["sum_sq"], "df": a["df"],
                          "mean square": a["sum_sq"] / a["df"] if a["df"] else None,
                          "F": a.get("F"), "p": a.get("p_value")} for name, a in sources])


def equation(model: dict, names: dict[str, str]) -> str:
    """The model in actual units, e.g. ``θ = 17.9 − 14.0·D + ...``, and what each symbol is."""
    terms = []
    for term, coef in model["coef_actual"].items():
        if term == "Intercept":
            terms.append(f"{coef:.4g}")
            continue
        sym = term.replace(":", "·").replace("^2", "²")
        terms.append(f"{'−' if coef < 0 else '+'} {abs(coef):.4g}·{sym}")
    where = ", ".join(f"{s} = {n}" for s, n in names.items())
    return f"θ = {' '.join(terms)}  ({where})"


def bbd_section(s: dict, results: Path) -> list[str]:
    resp, r = s["responses"], s["analysis"]
    if resp is None or r is None:
        return [stage_not_run("bbd", results)]
    names = r["parameters"]
    lines = ["Design and responses (analogue of Table 6; actual values):", "",
             md_table(_run_table(resp, ["run_id", *r["factors"], *names.values()])), ""]
    for key, table in (("full", "Table 7"), ("reduced", "Table 8")):
        m = r[key]
        fit = (f"R² {m['r2']:.4f}, adjusted R² {m['r2_adj']:.4f}, predicted R² {m['r2_pred']:.4f}, "
               f"std. dev. {m['std_dev']:.4g}°, CV {m['cv_pct']:.3g} %, adequate precision {m['adeq_precision']:.4g}, "
               f"lack-of-fit p {m['lack_of_fit_p']:.3g}")
        lines += [f"ANOVA of the {key} quadratic model (analogue of {table}; Type III, coded units): {fit}.", "",
                  md_table(_anova_table(m)), "", f"Equation, actual units: {equation(m, names)}", ""]
    pf = PAPER["reduced_fit"]
    lines += [f"Paper's reduced model (Table 8, Eq. 5): terms {', '.join(PAPER['reduced_terms'])}; R² {pf['r2']}, "
              f"adjusted {pf['r2_adj']}, predicted {pf['r2_pred']}, CV {pf['cv_pct']} %, adequate precision "
              f"{pf['adeq_precision']}, lack-of-fit p {pf['lack_of_fit_p']}; {PAPER['equation']}.", ""]
    return lines + figures_md(s, results)


def calibrated_table(study: dict, factors: pd.DataFrame) -> pd.DataFrame | None:
    """Each factor: this study's value, the paper's, the measured coefficient."""
    opt = study["bbd"]["decisions"].get("optimum")
    if opt is None:
        return None
    measured = load_measured()
    rows = []
    for sym, row in factors.iterrows():
        ours = opt["value"].get(sym)
        paper = PAPER["optimum"].get(sym, PAPER["middle"].get(sym))
        q = MEASURED_OF.get(sym)
        rows.append({"factor": sym, "parameter": row["name"],
                     "this study": ours if ours is not None else float(row["centre"]),
                     "how": "calibrated" if ours is not None else "middle level",
                     "paper": paper, "paper how": "calibrated" if sym in PAPER["optimum"] else "middle level",
                     "measured": lookup(measured, *q) if q else None})
    return pd.DataFrame(rows)


def verify_section(s: dict, study: dict, factors: pd.DataFrame, results: Path) -> list[str]:
    lines = []
    cal = calibrated_table(study, factors)
    if cal is not None:
        lines += ["Calibrated parameters beside the paper's and the measured coefficients "
                  "(`doe_tables/measured.csv`: inclined plane and drop tests):", "", md_table(cal), ""]
    resp, v = s["responses"], s["analysis"]
    if resp is None or v is None:
        return lines + [stage_not_run("verify", results, "Verification: not run yet")]
    tab = _run_table(resp, ["run_id", "seed"])
    tab.insert(2, "relative error [%]", v["relative_errors_pct"])
    paper_mean = float(np.mean(PAPER["verification"]))
    lines += ["Verification runs at that point (distinct seeds):", "", md_table(tab), "",
              f"Mean {v['mean']:.3f}° (sd {v['std']:.3g}°) against the measured {v['measured']:g}°; mean relative "
              f"error {v['mean_relative_error_pct']:.2f} % (s.e. {v['error_of_mean_pct']:.2f}); error of the mean "
              f"{v['relative_error_of_mean_pct']:.2f} %; one-sample t-test t = {v['t']:.3g}, {v['df']} df, "
              f"p = {v['t_test_p']:.3g} ({'' if v['significant'] else 'not '}significantly different"
              f" at α = {v['alpha']:g}). The model predicted {v['predicted']:.3f}° (prediction interval "
              f"{v['prediction_interval'][0]:.2f}–{v['prediction_interval'][1]:.2f}°).", "",
              f"Paper: {', '.join(map(str, PAPER['verification']))}°, mean {paper_mean:.2f}°, average error "
              f"{PAPER['mean_relative_error_pct']} %, not significantly different (P > 0.05).", ""]
    return lines + figures_md(s, results)


def costs_section(study: dict) -> list[str]:
    rows = []
    for st in STAGES:
        resp = study[st]["responses"]
        if resp is None:
            continue
        w = pd.to_numeric(resp["wall_time_s"], errors="coerce")
        rows.append({"stage": st, "profile": (study[st]["stage"] or {}).get("profile"), "runs": len(resp),
                     "ok": int((resp["status"] == "ok").sum()), "failed": int((resp["status"] == "failed").sum()),
                     "total [h]": w.sum() / 3600, "mean per run [s]": w.mean(), "max [s]": w.max()})
    if not rows:
        return ["No runs yet."]
    df = pd.DataFrame(rows)
    total = df["total [h]"].sum()
    return ["Wall time of each run as measured by the run itself (`wall_time_s`; per run in the tables above):",
            "", md_table(df), "", f"Total: {int(df['runs'].sum())} runs, {total:.3g} h of single-core wall time."]


def _run_params(study: dict) -> dict | None:
    """The resolved parameters of the first finished screening run (profile settings)."""
    resp = study["pb"]["responses"]
    if resp is None:
        return None
    for _, row in resp.iterrows():
        path = study["pb"]["dir"] / str(row["run_id"]) / "result.json"
        if path.is_file():
            return json.loads(path.read_text(encoding="utf-8"))
    return None


def eff_symbols(scr: dict) -> list[str]:
    """The screened factors that also are in the paper's Table 4."""
    return [x for x in scr["effects"] if x in PAPER["effect"]]


def differences(study: dict, factors: pd.DataFrame) -> list[str]:
    """Plain statements of where this study's results differ from the paper's and what it means."""
    out = []
    res = _run_params(study)
    if res is not None:
        p = res["params"]
        if "fake" in str(res.get("yade_version", "")):
            out.append("**These results come from a FAKE per-run command (a test stand-in), not from YADE: "
                       "they say nothing about quinoa.**")
        if p["profile"] != "paper":
            out.append(f"The runs used the `{p['profile']}` profile ({p['n_grains']} grains, "
                       f"{p['chassis_diameter'] * 1e3:g} mm chassis {p['outlet_height'] * 1e3:g} mm under the outlet, "
                       f"E = {p['young_quinoa'] / 1e6:g} MPa, time step {p['timestep_fraction']:g} T_R), not the "
                       "paper's conditions (7,000 grains, 50 mm chassis 50 mm under the outlet, E = 390 MPa): "
                       "angles and calibrated values are not comparable with the paper's in absolute terms.")
    scr = study["pb"]["analysis"]
    sig = study["pb"]["decisions"].get("significant")
    if scr is not None and sig is not None:
        ours, paper = set(sig["value"]), set(PAPER["significant"])
        if ours == paper:
            out.append(f"The screening kept the paper's factors {', '.join(sorted(ours))}.")
        else:
            eff = scr["effects"]
            out.append(f"The screening kept {', '.join(sorted(ours))}, the paper {', '.join(sorted(paper))}: "
                       + "; ".join(f"{x} ({factors.at[x, 'name']}) is {'kept' if x in ours else 'not kept'} here "
                                   f"(p = {eff[x]['p_value']:.3g}, effect {eff[x]['effect']:+.3g}°)"
                                   for x in sorted(ours ^ paper))
                       + ". Later stages therefore vary other parameters than the paper's.")
        flipped = [x for x in eff_symbols(scr) if np.sign(scr["effects"][x]["effect"]) != np.sign(PAPER["effect"][x])
                   and (x in ours or x in paper)]
        if flipped:
            out.append("Effects of opposite sign to the paper's Table 4: " + ", ".join(
                f"{x} ({scr['effects'][x]['effect']:+.3g}° here, {PAPER['effect'][x]:+.3g}° in the paper)"
                for x in flipped) + ".")
    r = study["bbd"]["analysis"]
    if r is not None and set(r["factors"]) == set(PAPER["significant"]):
        ours_t, paper_t = set(r["reduced"]["terms"]), set(PAPER["reduced_terms"])
        if ours_t != paper_t:
            out.append(f"The reduced model's terms differ from Table 8's: here {', '.join(sorted(ours_t))}; "
                       f"missing {', '.join(sorted(paper_t - ours_t)) or 'none'}, extra "
                       f"{', '.join(sorted(ours_t - paper_t)) or 'none'}.")
    cal = calibrated_table(study, factors)
    if cal is not None:
        parts, below, above = [], [], []
        for _, row in cal[cal["how"] == "calibrated"].iterrows():
            paper = row["paper"]
            txt = f"{row['factor']} ({row['parameter']}) {row['this study']:.3g} vs the paper's {paper:g}"
            if row["measured"] is not None:
                txt += f" and the measured {row['measured']:g}"
                (below if row["this study"] < row["measured"] else above).append(row["factor"])
            parts.append(txt)
        out.append("Calibrated values: " + "; ".join(parts) + ".")
        if above:
            out.append(f"Unlike the paper's calibrated friction coefficients, the calibrated {', '.join(above)} "
                       "lie above the measured coefficients.")
        if below:
            out.append(f"As in the paper, the calibrated {', '.join(below)} lie below the measured coefficients: "
                       "calibrated values are effective parameters of this model (six-sphere grains, YADE's "
                       "elastic–plastic rolling resistance instead of EDEM's constant torque, Hertz–Mindlin "
                       "without EDEM's damping formula) that make the simulated heap match the measured angle; "
                       "they are not material properties, and they do not transfer between codes (at the paper's "
                       "point a full-size YADE heap measured about 25° against the paper's 28.3°).")
    v = study["verify"]["analysis"]
    if v is not None:
        verdict = ("differs significantly from" if v["significant"] else "does not differ significantly from")
        out.append(f"Verification: mean relative error {v['mean_relative_error_pct']:.2f} % (paper "
                   f"{PAPER['mean_relative_error_pct']} %); the mean angle {verdict} the measured one "
                   f"(p = {v['t_test_p']:.3g}; the paper: not significant)."
                   + (" The repeats miss the target by more than their own scatter explains: either the "
                      "reduced model is off at this point or so few repeats underestimate the run-to-run "
                      "scatter; more repeats (stage verify --repeats) would tell which."
                      if v["significant"] else ""))
    return out or ["Nothing to compare yet."]


# ---------------------------------------------------------------- side studies

# bench_profiles.py's figures: label of each (its FIGURES, in its order); others are shown by key.
PROFILE_FIGURES: dict[str, str] = {
    "wall_time_s": "wall time [s]", "steps_per_s": "steps per second", "simulated_time_s": "simulated time [s]",
    "grains_generated": "grains fed", "grains_on_chassis": "grains on the chassis",
    "peak_memory_mb": "peak memory [MB]", "angle_height_deg": "angle Eq. 1 [°]",
}
# ratio_paper_over_fast key -> figure it is the ratio of
PROFILE_RATIOS: dict[str, str] = {"wall_time": "wall_time_s", "steps_per_s": "steps_per_s"}


def _num(v: Any) -> float | None:
    """``v`` as a finite float, ``None`` if it is missing, NaN or not a number."""
    if isinstance(v, bool) or v is None:
        return None
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _fmt(v: Any, spec: str) -> str | None:
    """``v`` formatted with ``spec`` (e.g. ``".2f"``), ``None`` (shown as –) if it is not a finite number."""
    x = _num(v)
    return None if x is None else format(x, spec)


def _sig(v: Any) -> str | None:
    """A figure to 4 significant digits, large ones in full with thousands separators (90,000, not 9e+04)."""
    x = _num(v)
    if x is None:
        return None
    return f"{x:,.0f}" if abs(x) >= 1e4 else f"{x:.4g}"


def _interval(pair: Any, spec: str = ".2f", unit: str = "°") -> str:
    """``[lo, hi]`` as ``lo–hi unit``; ``–`` if either end is missing."""
    if not isinstance(pair, (list, tuple)) or len(pair) != 2:
        return "–"
    lo, hi = _fmt(pair[0], spec), _fmt(pair[1], spec)
    return "–" if lo is None or hi is None else f"{lo} to {hi}{unit}"


def _shown_path(path: Path) -> str:
    """``path`` as a command would name it: relative to the repository when inside it."""
    try:
        return Path(path).resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return str(path)


def not_run(command: str, what: str = "") -> str:
    """The line of a missing file: ``<what>not run yet: `command```.

    Parameters
    ----------
    command
        The command that writes the file.
    what
        Optional lead-in, e.g. ``"Sequential calibration: "``.

    Returns
    -------
    str
        One markdown line.
    """
    return f"{what}not run yet: `{command}`"


def stage_not_run(stage: str, results: Path, what: str = "Not run yet") -> str:
    """The line of a chain stage that has not run: the command of the whole chain and of the stage alone."""
    r = _shown_path(results)
    return (f"{what}: `./run_all.sh --results {r}` runs it with the stages before it (this stage alone: "
            f"`.venv/bin/python -m analysis stage {stage} --results {r}`).")


def include_markdown(path: Path, shift: int = 2) -> list[str]:
    """A markdown file's lines as they are, its headings ``shift`` levels down (to nest under a section).

    Parameters
    ----------
    path
        The file (UTF-8).
    shift
        Levels added to each heading (at most level 6); lines in code fences are left alone.

    Returns
    -------
    list of str
        The lines, trailing blank lines dropped.
    """
    out: list[str] = []
    fence = False
    for line in path.read_text(encoding="utf-8").splitlines():
        if line.lstrip().startswith(("```", "~~~")):
            fence = not fence
        elif not fence and re.match(r"#{1,6} ", line):
            hashes = len(line) - len(line.lstrip("#"))
            line = "#" * min(6, hashes + shift) + line[hashes:]
        out.append(line)
    while out and not out[-1].strip():
        out.pop()
    return out


def fidelity_studies() -> dict[str, tuple[str, str]]:
    """Each fidelity study's title and reference group, from :data:`analysis.study.fidelity.STUDIES`.

    Returns
    -------
    dict
        ``{study: (doc, reference group)}``.
    """
    return {name: (st.doc, st.reference) for name, st in fidelity.STUDIES.items()}


def _largest_difference(sub: pd.DataFrame, reference: str | None) -> str:
    """The sentence on a fidelity study's largest |difference| to its reference group."""
    ref = f"`{reference}`" if reference else "the reference group"
    others = sub if reference is None else sub[sub["group"] != reference]
    others = others[pd.to_numeric(others["diff_deg"], errors="coerce").notna()]
    if reference is None:
        others = others[others["diff_deg"].astype(float) != 0]
    if others.empty:
        return (f"No paired difference yet: {ref} has no finished runs at the same points and seeds as the "
                "other groups.")
    r = others.loc[others["diff_deg"].astype(float).abs().idxmax()]
    d, half = float(r["diff_deg"]), _num(r["diff_ci95_deg"])
    txt = f"Largest |difference| to {ref}: {d:+.2f}° (`{r['group']}` at the {r['point']} point)"
    if half is None:
        return txt + "; no 95 % interval (fewer than two seed pairs)."
    contains = abs(d) <= half
    return (txt + f", 95 % CI {d - half:+.2f} to {d + half:+.2f}°: the interval "
            + ("contains 0 (not distinguishable from seed noise with these seeds)." if contains else
               "does not contain 0 (a real difference)."))


def fidelity_section(results: Path) -> list[str]:
    """Tables of ``<results>/fidelity/fidelity.csv``: per study, point and group, and its largest difference.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines; a "not run yet" line when the file is missing.
    """
    path = results / "fidelity" / "fidelity.csv"
    if not path.is_file():
        return [not_run(f".venv/bin/python benchmarks/fidelity.py --out {_shown_path(results / 'fidelity')}",
                        "Fidelity of the `fast` profile: ")]
    table = pd.read_csv(path)
    if table.empty:
        return ["Fidelity of the `fast` profile: `fidelity/fidelity.csv` holds no finished run."]
    studies = fidelity_studies()
    lines = ["Fidelity of the `fast` profile (`fidelity/fidelity.csv`, `benchmarks/fidelity.py`): each study sets "
             "one saving of the `fast` profile back towards the paper's setting and runs the same points with the "
             "same seeds. Angle: Eq. (1) [°], mean and sd over the seeds; difference: the group minus the study's "
             "reference group, paired by seed, with the half width of its 95 % confidence interval.", ""]
    for study, sub in table.groupby("study", sort=False):
        doc, reference = studies.get(str(study), (None, None))
        tab = pd.DataFrame({
            "point": sub["point"], "group": sub["group"],
            "reference": ["yes" if g == reference else "" for g in sub["group"]],
            "runs": sub["n"].astype(int),
            "angle mean [°]": [_fmt(v, ".2f") for v in sub["angle_mean_deg"]],
            "sd [°]": [_fmt(v, ".2f") for v in sub["angle_sd_deg"]],
            "profile angle [°]": [_fmt(v, ".2f") for v in sub["profile_mean_deg"]],
            "difference [°]": [_fmt(v, "+.2f") for v in sub["diff_deg"]],
            "95 % CI ± [°]": [_fmt(v, ".2f") for v in sub["diff_ci95_deg"]],
            "wall median [s]": [_fmt(v, ".0f") for v in sub["wall_median_s"]],
        })
        if reference is None:
            tab = tab.drop(columns="reference")
        title = f"`{study}`: {doc}" if doc else f"`{study}`"
        lines += [f"### {title}", "", md_table(tab), "", _largest_difference(sub, reference), ""]
    return lines[:-1]


def profiles_section(results: Path) -> list[str]:
    """The fast profile's figures against the paper profile's, from ``<results>/speed/profiles.json``.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines: the table (median of the fast runs with their range, the paper
        figure, the ratio paper/fast) and whether the paper's wall time is a projection;
        a "not run yet" line when the file is missing.
    """
    path = results / "speed" / "profiles.json"
    if not path.is_file():
        r = _shown_path(results)
        return [not_run(f".venv/bin/python benchmarks/bench_profiles.py --fast {r}/fidelity/paper_point/fast "
                        f"--paper {r}/paper_full/run --json > {r}/speed/profiles.json",
                        "Cost per run, `fast` against `paper` profile: ")]
    p = json.loads(path.read_text(encoding="utf-8"))
    fast, paper = p.get("fast", {}), p.get("paper", {})
    ratios = {PROFILE_RATIOS.get(k, k): v for k, v in p.get("ratio_paper_over_fast", {}).items()}
    keys = [k for k in PROFILE_FIGURES if k in fast] + [
        k for k in fast if k not in PROFILE_FIGURES and k != "n" and not k.endswith("_range")]
    rows = []
    for k in keys:
        rng = fast.get(k + "_range")
        pv = _sig(paper.get(k))
        if pv is not None and k == "wall_time_s" and paper.get("projected"):
            pv += " (projected)"
        rows.append({"figure": PROFILE_FIGURES.get(k, k), "fast (median)": _sig(fast.get(k)),
                     "fast range": None if not isinstance(rng, list) or len(rng) != 2 else
                     f"{_sig(rng[0])}–{_sig(rng[1])}",
                     "paper": pv, "paper / fast": _fmt(ratios.get(k), ".3g")})
    point = ", ".join(f"{k} = {v:g}" for k, v in p.get("point", {}).items())
    lines = [f"Cost per run, `fast` against `paper` profile (`speed/profiles.json`, "
             f"`benchmarks/bench_profiles.py`), at {point or 'one parameter point'}: {fast.get('n', '?')} fast "
             f"run(s), medians; the paper profile's "
             + ("run not finished (see below)." if paper.get("projected")
                else f"{paper.get('n', '?')} finished run(s)."),
             "", md_table(pd.DataFrame(rows)), ""]
    wall = _num(ratios.get("wall_time_s"))
    if wall is not None:
        txt = f"A paper-profile run costs {wall:.3g} times the wall time of a fast one"
        wp, wf = _num(paper.get("wall_time_s")), _num(fast.get("wall_time_s"))
        if wp is not None and wf is not None:
            txt += f" ({_sig(wp)} s = {wp / 3600:.3g} h against {_sig(wf)} s)"
        lines.append(txt + ".")
    if paper.get("projected"):
        txt = "The paper profile's wall time is a **projection**, not a measurement: its run"
        done, wdone = _num(paper.get("simulated_time_done_s")), _num(paper.get("wall_time_done_s"))
        if done is not None and wdone is not None:
            txt += f" had simulated {done:.3g} s in {_sig(wdone)} s ({wdone / 3600:.3g} h) of wall time"
        ratio, span = _num(paper.get("cost_ratio_over_span")), paper.get("span_s")
        if ratio is not None:
            txt += (f"; over {_interval(span, '.2f', ' s')} of simulated time it cost {ratio:.3g} times the fast "
                    "runs, and that ratio is applied to what the fast runs needed from there to rest")
        rng = paper.get("wall_time_range_s")
        if isinstance(rng, list) and len(rng) == 2 and _num(rng[0]) is not None and _num(rng[1]) is not None:
            txt += (f" (range over the fast runs {_sig(rng[0])}–{_sig(rng[1])} s, "
                    f"{rng[0] / 3600:.3g}–{rng[1] / 3600:.3g} h)")
        lines.append(txt + ".")
    return lines


def speed_section(results: Path) -> list[str]:
    """Section "Speed": the fidelity tables and the cost per run.

    See :func:`fidelity_section` and :func:`profiles_section`.

    Parameters
    ----------
    results
        The results folder.

    Returns
    -------
    list of str
        Markdown lines.
    """
    return [*fidelity_section(results), "", *profiles_section(results)]


def chain_runs(study: dict) -> dict[str, int]:
    """Finished runs (status ok) of each chain stage that has responses.

    Parameters
    ----------
    study
        :func:`load_study`'s result.

    Returns
    -------
    dict
        ``{stage: finished runs}``, only stages with a ``responses.csv``.
    """
    return {st: int((study[st]["responses"]["status"] == "ok").sum())
            for st in STAGES if study[st]["responses"] is not None}


def _point(values: dict[str, Any], symbols: Sequence[str]) -> str | None:
    """``E = 0.26, F = 0.38`` of the given symbols; ``None`` if none is there."""
    parts = [f"{s} = {values[s]:.4g}" for s in symbols if _num(values.get(s)) is not None]
    return ", ".join(parts) or None


def calibration_section(results: Path, study: dict, factors: pd.DataFrame) -> list[str]:
    """Section "Fewer runs": the sequential calibration beside the chain, and the fake benchmark.

    Parameters
    ----------
    results
        The results folder.
    study
        :func:`load_study`'s result (the chain's runs, optimum and verification).
    factors
        Factors table (parameter names, Table 2 ranges).

    Returns
    -------
    list of str
        Markdown lines: a table of runs used, chosen point, predicted angle with its
        interval, verification mean and errors for both methods; the consistent set's
        extent per factor; ``calibration_benchmark/fake_benchmark.md`` included. "Not
        run yet" lines name the commands of what is missing.
    """
    r = _shown_path(results)
    path = results / "calibrate" / "calibration.json"
    cal = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
    runs = chain_runs(study)
    v = study["verify"]["analysis"]
    opt = study["bbd"]["decisions"].get("optimum")
    lines: list[str] = []
    if cal is None:
        lines.append(not_run(f".venv/bin/python -m analysis calibrate --target {measured_angle():g} "
                             f"--out {r}/calibrate", "Sequential calibration: "))
        lines.append("")
    if not runs:
        lines += [not_run(f"./run_all.sh --results {r}", "The full chain: "), ""]
    if cal is not None or runs:
        tol = _num(cal.get("tolerance_pct")) if cal else None
        tol = 1.0 if tol is None else tol
        rows: dict[str, list[Any]] = {}
        if cal is not None:
            symbols = cal.get("factors", [])
            cv = cal.get("verification", {})
            level = _num(cal.get("level"))
            lev = f"{100 * level:g} % " if level is not None else ""
            rows["sequential calibration"] = [
                f"{cal.get('n_simulations')} ({cal.get('n_initial')} initial, {cal.get('n_sequential')} sequential, "
                f"{cal.get('n_verify')} verification; budget {cal.get('budget')})",
                _point(cal.get("chosen", {}), symbols),
                f"{_fmt(cal.get('predicted_deg'), '.2f')}° ({lev}interval of the mean "
                f"{_interval(cal.get('interval_mean_deg'))}, "
                f"of a new run {_interval(cal.get('interval_new_run_deg'))})",
                f"{_fmt(cv.get('mean'), '.2f')}° (n = {cv.get('n')})" if "mean" in cv else cv.get("note", "–"),
                _fmt(cv.get("relative_error_of_mean_pct"), ".2f"), _fmt(cv.get("mean_relative_error_pct"), ".2f"),
                "yes" if cal.get("reached") else "no"]
        if runs:
            pred = (opt or {}).get("predicted")
            bbd = study["bbd"]["analysis"] or {}
            level = _num((bbd.get("optimum") or {}).get("prediction_interval_level"))
            lev = f"{100 * level:g} % " if level is not None else ""
            rows["full chain"] = [
                f"{sum(runs.values())} (" + ", ".join(f"{st} {n}" for st, n in runs.items()) + ")",
                _point(opt["value"], list(opt["value"])) if opt else None,
                f"{_fmt(pred, '.2f')}° ({lev}prediction interval of a new run "
                f"{_interval((opt or {}).get('prediction_interval'))})" if _num(pred) is not None else None,
                f"{v['mean']:.2f}° (n = {v['n']})" if v else None,
                _fmt(v["relative_error_of_mean_pct"], ".2f") if v else None,
                _fmt(v["mean_relative_error_pct"], ".2f") if v else None,
                ("yes" if v["relative_error_of_mean_pct"] <= tol else "no") if v else None]
        names = ["runs used (finished)", "chosen point", "predicted angle", "verification mean",
                 "verification error [%] (of the mean)", "paper's average error [%] (mean of per-run errors)",
                 f"reached (mean within {tol:g} % of the target)"]
        tab = pd.DataFrame({"": names, **rows})
        lines += ["Runs used and error reached by the sequential calibration (`calibrate/calibration.json`, "
                  "`python -m analysis calibrate`) and by this study's chain (finished runs of "
                  + ", ".join(STAGES) + "; its verification stage):", "", md_table(tab), ""]
    if cal is not None:
        cs = cal.get("consistent_set", {})
        extent, region, chosen = cs.get("extent", {}), cal.get("region", {}), cal.get("chosen", {})
        rows_e = []
        for s in cal.get("factors", []):
            ext, reg = extent.get(s), region.get(s)
            rows_e.append({"factor": s, "parameter": factors.at[s, "name"] if s in factors.index else None,
                           "region": _interval(reg, ".3g", ""), "chosen": _fmt(chosen.get(s), ".4g"),
                           "consistent min": _fmt(ext[0], ".3g") if ext else None,
                           "consistent max": _fmt(ext[1], ".3g") if ext else None})
        share = _num(cs.get("share_of_region"))
        lines += [f"The consistent set (every point whose interval for the seed-averaged angle, widened by the "
                  f"measurement's uncertainty, contains the target; {cs.get('criterion', '')}) covers "
                  + (f"{100 * share:.3g} %" if share is not None else "an unknown share")
                  + " of the region; its extent per factor:", "", md_table(pd.DataFrame(rows_e)), ""]
    bench = results / "calibration_benchmark" / "fake_benchmark.md"
    if bench.is_file():
        lines += ["Many seeds on analytic fakes ([`calibration_benchmark/fake_benchmark.md`]"
                  "(calibration_benchmark/fake_benchmark.md), included):", "", *include_markdown(bench)]
    else:
        lines.append(not_run(f".venv/bin/python benchmarks/bench_calibrate.py --seeds 100 --out "
                             f"{r}/calibration_benchmark", "Many-seed comparison on analytic fakes: "))
    while lines and not lines[-1]:
        lines.pop()
    return lines


def _variant_table(variants: dict[str, Any], target: float | None) -> list[str]:
    """Markdown table of the model-error variants' angles (errors only against a target), then their inputs."""
    rows = []
    for name, v in variants.items():
        row = {"variant": name, "runs": v.get("n"), "profile": v.get("profile"),
               "simulated mean [°]": _fmt(v.get("mean_deg"), ".2f"), "sd [°]": _fmt(v.get("sd_deg"), ".2f"),
               "95 % CI of the mean": _interval(v.get("ci95_deg"))}
        if target is not None:
            row |= {"measured [°]": _fmt(target, ".2f"), "error [°]": _fmt(v.get("error_deg"), "+.2f"),
                    "error [%]": _fmt(v.get("error_pct"), "+.1f")}
        rows.append(row | {"wall median [s]": _fmt(v.get("wall_time_s_median"), ".0f")})
    lines = [md_table(pd.DataFrame(rows)), ""]
    for name, v in variants.items():
        settings = v.get("settings") or {}
        inputs = ", ".join(f"{k} = {x:.4g}" if _num(x) is not None else f"{k} = {x}"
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
        m = _num(measured.get(key))
        row: dict[str, Any] = {"quantity": label, "measured": _fmt(m, spec)}
        for name, g in grains.items():
            x = _num(g.get(key))
            err = f" ({100 * (x - m) / m:+.1f} %)" if x is not None and m else ""
            row[f"`{name}`"] = (_fmt(x, spec) or "–") + err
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
    rows = [{"term": t, "meaning": meaning.get(t, t), "effect [°]": _fmt(x.get("effect_deg"), "+.2f"),
             "95 % CI": _interval(x.get("ci95_deg"), "+.2f"), "p": _fmt(x.get("p_value"), ".3g")}
            for t, x in parts["terms"].items()]
    return ["", f"The 2 × 2 of grain and inputs (OLS `angle ~ shape * inputs`, 0/1 codes, pooled error: residual "
                f"sd {_fmt(parts.get('residual_sd_deg'), '.2f')}°, {parts.get('df_resid')} degrees of freedom):", "",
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
    return (f"|error| {_fmt(gain.get('abs_error_before_deg'), '.2f')}° → "
            f"{_fmt(gain.get('abs_error_after_deg'), '.2f')}° "
            f"(reduction {_fmt(gain.get('abs_error_reduction_deg'), '+.2f')}°)")


def _verdict(ci: list[Any]) -> str:
    """Whether a shift's 95 % interval contains 0, as a clause ('' if the interval is missing)."""
    lo, hi = _num(ci[0]), _num(ci[1])
    if lo is None or hi is None:
        return ""
    return "; the interval contains 0: no shift shown at these seeds" if lo <= 0 <= hi else "; the interval excludes 0"


def _shift_text(gain: dict[str, Any]) -> str:
    """'mean shift +x°, Welch 95 % CI [..], p = ..' and whether the interval excludes 0."""
    ci = gain.get("mean_shift_ci95_deg") or [None, None]
    return (f"mean shift {_fmt(gain.get('mean_shift_deg'), '+.2f')}°, Welch 95 % CI {_interval(ci, '+.2f')}, "
            f"p = {_fmt(gain.get('welch_p'), '.3g')}{_verdict(ci)}")


def _pooled_text(gain: dict[str, Any]) -> str:
    """The gain's equal-variance interval as a sentence, or '' without one."""
    pooled = gain.get("pooled")
    if not pooled:
        return ""
    ci = pooled.get("mean_shift_ci95_deg") or [None, None]
    df = pooled.get("df")
    return (f" With the run-to-run variance pooled over both variants (equal spreads assumed; sd "
            f"{_fmt(pooled.get('sd_deg'), '.2f')}°, {df} degree{'' if df == 1 else 's'} of freedom), the shift's "
            f"95 % CI is {_interval(ci, '+.2f')}, p = {_fmt(pooled.get('p'), '.3g')}{_verdict(ci)}.")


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
    r = _shown_path(results)
    folder = results / "model_error"
    path = folder / "summary.json"
    lines: list[str] = []
    if not path.is_file():
        lines.append(not_run(f".venv/bin/python -m analysis model-error summary --results {r}",
                             "Measured against simulated: ")
                     + f" (after `.venv/bin/python -m analysis model-error run measured --results {r}` and "
                       "`... run extended`)")
    else:
        s = json.loads(path.read_text(encoding="utf-8"))
        target = _num(s.get("target_deg"))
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
                         f"{_error_change(p)}, mean shift {_fmt(p.get('mean_shift_deg'), '+.2f')}°."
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


def build_report(results: Path) -> str:
    """The whole report as markdown."""
    factors = contract.factors()
    study = load_study(results)
    steepest = study["steepest"]["analysis"]
    target = steepest["target"] if steepest else measured_angle()
    measured = measured_angle()
    where = ("the measured repose angle, `doe_tables/measured.csv`" if target == measured else
             f"given with --target; the measured repose angle is {measured:g}°")
    lines = ["# Calibration of quinoa DEM parameters on the repose angle: study report", "",
             f"Written by `python -m analysis stage report` on {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())} "
             f"from the files under `{results.name}/`; regenerate it instead of editing it. Target: {target:g}° "
             f"({where}). Angles are the paper's Eq. (1), θ = arctan(2l/D), unless a column says \"profile\" "
             "(a line fitted to the heap's flanks).", "",
             "## Where this study differs from the paper", "",
             *[f"- {t}" for t in differences(study, factors)], "",
             "## Decisions", "", *decisions_section(study), "",
             "## 1. Plackett–Burman screening", "", *pb_section(study["pb"], factors, results), "",
             "## 2. Steepest ascent", "", *steepest_section(study["steepest"], results), "",
             "## 3. Box–Behnken design and response surface", "", *bbd_section(study["bbd"], results), "",
             "## 4. Calibrated parameters and verification", "",
             *verify_section(study["verify"], study, factors, results), "",
             "## Run costs", "", *costs_section(study), "",
             "## Speed: the fast profile against the paper profile", "", *speed_section(results), "",
             "## Fewer runs: sequential calibration against the full chain", "",
             *calibration_section(results, study, factors), "",
             "## Model error: what the simulation gets wrong", "", *model_error_section(results), ""]
    return "\n".join(lines)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``stage report``."""
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.epilog = __doc__
    add_common(parser, runs=False, target=False)


def main(args: argparse.Namespace) -> int:
    """Write ``<results>/report.md``."""
    path = Path(args.results) / "report.md"
    write_text(path, build_report(Path(args.results)))
    print(f"[report] wrote {path}")
    return 0
