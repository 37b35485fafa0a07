"""Section "Fewer runs": the sequential calibration beside the chain's own runs."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import pandas as pd

from analysis.contract import measured_angle
from analysis.report.markdown import fmt, include_markdown, interval, md_table, not_run, num, shown_path
from analysis.layout import CALIBRATE, CALIBRATION_JSON, STAGES

__all__ = ["chain_runs", "point_text", "calibration_section"]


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


def point_text(values: dict[str, Any], symbols: Sequence[str]) -> str | None:
    """``E = 0.26, F = 0.38`` of the given symbols; ``None`` if none is there."""
    parts = [f"{s} = {values[s]:.4g}" for s in symbols if num(values.get(s)) is not None]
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
    r = shown_path(results)
    path = results / CALIBRATE / CALIBRATION_JSON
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
        tol = num(cal.get("tolerance_pct")) if cal else None
        tol = 1.0 if tol is None else tol
        rows: dict[str, list[Any]] = {}
        if cal is not None:
            symbols = cal.get("factors", [])
            cv = cal.get("verification", {})
            level = num(cal.get("level"))
            lev = f"{100 * level:g} % " if level is not None else ""
            rows["sequential calibration"] = [
                f"{cal.get('n_simulations')} ({cal.get('n_initial')} initial, {cal.get('n_sequential')} sequential, "
                f"{cal.get('n_verify')} verification; budget {cal.get('budget')})",
                point_text(cal.get("chosen", {}), symbols),
                f"{fmt(cal.get('predicted_deg'), '.2f')}° ({lev}interval of the mean "
                f"{interval(cal.get('interval_mean_deg'))}, "
                f"of a new run {interval(cal.get('interval_new_run_deg'))})",
                f"{fmt(cv.get('mean'), '.2f')}° (n = {cv.get('n')})" if "mean" in cv else cv.get("note", "–"),
                fmt(cv.get("relative_error_of_mean_pct"), ".2f"), fmt(cv.get("mean_relative_error_pct"), ".2f"),
                "yes" if cal.get("reached") else "no"]
        if runs:
            pred = (opt or {}).get("predicted")
            bbd = study["bbd"]["analysis"] or {}
            level = num((bbd.get("optimum") or {}).get("prediction_interval_level"))
            lev = f"{100 * level:g} % " if level is not None else ""
            rows["full chain"] = [
                f"{sum(runs.values())} (" + ", ".join(f"{st} {n}" for st, n in runs.items()) + ")",
                point_text(opt["value"], list(opt["value"])) if opt else None,
                f"{fmt(pred, '.2f')}° ({lev}prediction interval of a new run "
                f"{interval((opt or {}).get('prediction_interval'))})" if num(pred) is not None else None,
                f"{v['mean']:.2f}° (n = {v['n']})" if v else None,
                fmt(v["relative_error_of_mean_pct"], ".2f") if v else None,
                fmt(v["mean_relative_error_pct"], ".2f") if v else None,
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
                           "region": interval(reg, ".3g", ""), "chosen": fmt(chosen.get(s), ".4g"),
                           "consistent min": fmt(ext[0], ".3g") if ext else None,
                           "consistent max": fmt(ext[1], ".3g") if ext else None})
        share = num(cs.get("share_of_region"))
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
