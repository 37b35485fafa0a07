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
"""
from __future__ import annotations

import argparse
import json
import math
import time
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import pandas as pd

from analysis.measured import load_measured, lookup
from analysis.stages.common import RESPONSE, STAGES, add_common, measured_angle, stage_dir, write_text
from analysis.tables import read_factors

# The paper's results (source in each comment).
PAPER: dict[str, Any] = {
    "significant": ["E", "F", "G"],  # Table 4 and the text after it
    # Table 4: effects [deg] and contributions [%] (C's effect as printed; its SS gives -1.655)
    "effect": {"A": -0.14, "B": 0.48, "C": -1.62, "D": -1.80, "E": 10.79, "F": 3.62, "G": 9.21, "H": 2.19},
    "contribution_pct": {"A": 0.01, "B": 0.10, "C": 1.16, "D": 1.38, "E": 49.14, "F": 5.53, "G": 35.82, "H": 2.03},
    "best_step": 2,  # Table 5: E 0.3, F 0.38, G 0.07, relative error 2.07 %
    "best_step_point": {"E": 0.30, "F": 0.38, "G": 0.07},
    "bbd_levels": {"E": (0.20, 0.40), "F": (0.31, 0.45), "G": (0.04, 0.10)},  # Table 6: steps 1 and 3
    "reduced_terms": ["E", "F", "G", "E:F", "E:G", "E^2", "F^2"],  # Table 8
    "reduced_fit": {"r2": 0.994, "r2_adj": 0.987, "r2_pred": 0.955, "cv_pct": 1.39, "adeq_precision": 41.084,
                    "lack_of_fit_p": 0.1347},  # Table 8
    # Eq. (5), actual units
    "equation": "θ = −14.25 + 37.88E + 133.56F + 7.25G + 72.50EF + 175.83EG − 66.69E² − 173.86F²",
    "optimum": {"E": 0.26, "F": 0.38, "G": 0.08},  # abstract, conclusions
    "middle": {"A": 0.25, "B": 0.36, "C": 0.38, "D": 0.50, "H": 0.11},  # the text after Table 4
    "verification": [28.55, 28.05, 28.37],  # text after Fig. 6: mean 28.32, "average error 0.86 %"
    "mean_relative_error_pct": 0.86,
}
# Which measured coefficient each factor corresponds to (quantity, pair in measured.csv).
MEASURED_OF: dict[str, tuple[str, str]] = {
    "C": ("restitution", "quinoa-quinoa"), "D": ("restitution", "quinoa-PLA"),
    "E": ("static_friction", "quinoa-quinoa"), "F": ("static_friction", "quinoa-PLA"),
    "G": ("rolling_friction", "quinoa-quinoa"), "H": ("rolling_friction", "quinoa-PLA"),
}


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
        return ["Not run yet."]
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
        return ["Not run yet."]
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
        return ["Not run yet."]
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
        return lines + ["Verification: not run yet."]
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


def build_report(results: Path) -> str:
    """The whole report as markdown."""
    factors = read_factors()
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
             "## Run costs", "", *costs_section(study), ""]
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
