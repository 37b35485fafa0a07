"""The rest threshold chosen from the committed full-size traces (the stop rule: docs/model.md "Generation and stop").

Usage::

    .venv/bin/python benchmarks/rest_threshold.py            # writes results/rest_threshold/
    .venv/bin/python benchmarks/rest_threshold.py --print    # the Markdown to stdout, no file written

Finds every finished full-size run under ``results/`` (``result.json`` with status ok,
``chassis_diameter`` 0.05 m and ``n_grains`` 7000; ``_superseded`` folders skipped),
replays the run's rest rule on its ``trace.csv`` for each candidate threshold
(:func:`analysis.stats.rest.rest_stop`, the run's own ``rest_window_s``) and takes the
largest candidate that keeps the apex reading (Eq. 1) within 0.05 deg and the flank fit
within 0.3 deg of the run's final readings (``result.json``) on every full-size trace
that logs the readings (:func:`analysis.stats.rest.choose_threshold`, judged at the
stop row and the row before: the real stop lies between them). Full-size runs whose
trace has no readings (older model) give the wall time saved only; the reduced-heap
profile-check runs (``results/profile_check_old_model``, readings logged, not full size) are
summarised beside, not judged.

Writes ``results/rest_threshold/rest_threshold.csv`` (one row per full-size trace with
readings and candidate: the columns of ``rest_stop`` plus ``run``, ``profile``,
``meets``) and ``rest_threshold.md`` (the command, the choice, the evidence).

Writes ``results/rest_threshold/funnel_left.md`` too: the rule with ``funnel_left_fraction``
0.01 replayed on every finished run under ``results/edem_rolling`` (run while rest waited for
an empty funnel), at the run's own threshold and window; the runs it would have stopped more
than 0.1 s of simulated time earlier, with the grains then left in the funnel, the apex
reading (Eq. 1) at that stop minus the run's final one, and the wall time it saves.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

import pandas as pd

from analysis.fileio import write_if_changed
from analysis.mdtable import md_table
from analysis.paths import RESULTS, ROOT
from analysis.stats import rest

CANDIDATES = (3e-3, 2e-3, 1.5e-3, 1e-3, 7e-4, 5e-4, 3e-4, 2e-4, 1e-4)
APEX_TOL, FLANK_TOL = 0.05, 0.3
OUT = RESULTS / "rest_threshold"
COMMAND = ".venv/bin/python benchmarks/rest_threshold.py"
REDUCED = RESULTS / "profile_check_old_model"
FULL_SIZE = {"chassis_diameter": 0.05, "n_grains": 7000}
# The funnel rule's evidence: runs made while rest waited for an empty funnel, replayed at 1 %.
FUNNEL_RUNS = RESULTS / "edem_rolling"
FUNNEL_FRACTION = 0.01
HELD_S = 0.1  # simulated time [s] a lodged grain must hold a run to be listed


def _rel(p: Path) -> str:
    return p.relative_to(ROOT).as_posix()


def finished_runs(root: Path) -> list[dict[str, Any]]:
    """Every run folder under ``root`` with a ``trace.csv`` and a ``result.json`` of status ok."""
    out = []
    for res_path in sorted(root.rglob("result.json")):
        folder = res_path.parent
        if "_superseded" in folder.parts or not (folder / "trace.csv").exists():
            continue
        try:
            res = json.loads(res_path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError):
            continue
        if res.get("status") != "ok" or not isinstance(res.get("params"), dict):
            continue
        res["folder"] = folder
        out.append(res)
    return out


def is_full_size(res: dict[str, Any]) -> bool:
    p = res["params"]
    return all(p.get(k) == v for k, v in FULL_SIZE.items())


def load_trace(res: dict[str, Any]) -> pd.DataFrame:
    return pd.read_csv(res["folder"] / "trace.csv")


def has_readings(trace: pd.DataFrame) -> bool:
    return rest.APEX in trace.columns and trace[rest.APEX].notna().any()


def model_of(res: dict[str, Any]) -> str:
    """What a run ran, in a few words: profile, quinoa modulus, rolling model, step, threshold, commit."""
    p = res["params"]
    rolling = "rolling caps recorded" if res.get("rolling") else "no rolling record (older model)"
    commit = (res.get("provenance") or {}).get("commit")
    changed = (", continued under --allow-model-change (marked model_changed)"
               if res.get("model_changed") else "")
    return (f"profile `{res.get('profile')}`, E_q = {p.get('young_quinoa', float('nan')) / 1e6:g} MPa, "
            f"rolling_model {p.get('rolling_model', 'n/a')}, rolling_fix_period {p.get('rolling_fix_period', 'n/a')}, "
            f"{rolling}, {p.get('timestep_fraction', float('nan')):g} T_R, stopped at ke_threshold "
            f"{p.get('ke_threshold', float('nan')):g}" + (f", commit {commit[:7]}" if commit else "") + changed)


def _kw(res: dict[str, Any]) -> dict[str, Any]:
    fin = {k: res.get(k) for k in rest.READINGS}
    return {"final": fin, "end": (res["simulated_time_s"], res["wall_time_s"]),
            "run_threshold": res["params"]["ke_threshold"] if res.get("stop_reason") == "rest" else None,
            "funnel_left": res["params"].get("funnel_left_fraction", 0.0)}  # 0 before the setting existed


def analyse(root: Path = RESULTS, candidates: tuple[float, ...] = CANDIDATES) -> dict[str, Any]:
    """The choice and its evidence from the run folders under ``root``."""
    runs = [r for r in finished_runs(root) if is_full_size(r)]
    judged, ke_only = [], []
    for r in runs:
        r["name"] = _rel(r["folder"]) if r["folder"].is_relative_to(ROOT) else str(r["folder"])
        r["trace"] = load_trace(r)
        (judged if has_readings(r["trace"]) else ke_only).append(r)
    windows = {r["params"]["rest_window_s"] for r in runs}
    if len(windows) != 1:
        raise SystemExit(f"the full-size runs use different rest windows: {sorted(windows)}")
    window = windows.pop()
    if not judged:
        raise SystemExit(f"no full-size finished run with readings in its trace under {root}")
    kws = {r["name"]: _kw(r) for r in judged}
    choice = rest.choose_threshold(
        {r["name"]: r["trace"] for r in judged}, candidates, window, apex_tol=APEX_TOL, flank_tol=FLANK_TOL,
        finals={n: k["final"] for n, k in kws.items()}, ends={n: k["end"] for n, k in kws.items()},
        run_thresholds={n: k["run_threshold"] for n, k in kws.items() if k["run_threshold"] is not None},
        funnel_lefts={n: k["funnel_left"] for n, k in kws.items()})
    table = choice.table.rename(columns={"trace": "run"})
    table.insert(1, "profile", table["run"].map({r["name"]: r.get("profile") for r in judged}))
    extra = []
    for r in ke_only:
        k = _kw(r)
        for thr in sorted(candidates, reverse=True):
            s = rest.rest_stop(r["trace"], thr, window, final_t_s=k["end"][0], final_wall_s=k["end"][1],
                               run_threshold=k["run_threshold"], funnel_left=k["funnel_left"])
            extra.append({"run": r["name"], "threshold": thr, "stop_at": s["stop_at"],
                          "wall_saved_s": s["wall_saved_s"], "wall_saved_frac": s["wall_saved_frac"]})
    reduced = _reduced(root, choice.threshold, window)
    return {"choice": choice, "table": table, "judged": judged, "ke_only": ke_only, "extra": pd.DataFrame(extra),
            "window": window, "reduced": reduced, "candidates": candidates}


def _reduced(root: Path, threshold: float | None, window: float) -> pd.DataFrame:
    """The reduced-heap profile-check runs at the chosen threshold, by group (not judged)."""
    base = root / REDUCED.relative_to(RESULTS)
    if threshold is None or not base.exists():
        return pd.DataFrame()
    rows = []
    for r in finished_runs(base):
        tr = load_trace(r)
        if is_full_size(r) or not has_readings(tr):
            continue
        k = _kw(r)
        s = rest.rest_stop(tr, threshold, window, final=k["final"], final_t_s=k["end"][0], final_wall_s=k["end"][1],
                           run_threshold=k["run_threshold"], funnel_left=k["funnel_left"])
        rel = r["folder"].relative_to(base).parts
        rows.append({"group": "/".join(rel[:-1]) + "/" + rel[-1].split("_")[0], "stopped": s["stopped"],
                     "apex_signed": s[rest.APEX + "_dev"],
                     "apex": max(abs(s[rest.APEX + "_dev"]), abs(s[rest.APEX + "_dev_prev"])),
                     "flank": max(abs(s[rest.FLANK + "_dev"]), abs(s[rest.FLANK + "_dev_prev"])),
                     "saved": s["wall_saved_frac"]})
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    return df.groupby("group").agg(runs=("apex", "size"), stopped=("stopped", "sum"),
                                   apex_mean_signed=("apex_signed", "mean"), apex_median=("apex", "median"),
                                   apex_max=("apex", "max"),
                                   flank_median=("flank", "median"), flank_max=("flank", "max"),
                                   saved_median=("saved", "median")).reset_index()


def _n(x: float, fmt: str) -> str:
    """``x`` in ``fmt``, or a dash where it is unknown (no stop)."""
    return "–" if pd.isna(x) else format(x, fmt)


def _f(x: float, nd: int = 3) -> str:
    return _n(x, f"+.{nd}f")


def _short(run: str) -> str:
    """A run's folder and the folder above it (``default/paper_s1``): the name alone is ambiguous."""
    return "/".join(Path(run).parts[-2:])


def render(a: dict[str, Any]) -> str:
    ch, t = a["choice"], a["table"]
    thr = "none" if ch.threshold is None else f"{ch.threshold:g}"
    own = ", ".join(f"{x:g}" for x in sorted({r["params"]["ke_threshold"] for r in a["judged"]}))
    funnel = ", ".join(f"{x:g}" for x in sorted({_kw(r)["funnel_left"] for r in a["judged"]}))
    L = [f"<!-- made by: {COMMAND} -->", "# Rest threshold from the full-size traces", "",
         f"Command: `{COMMAND}` (module `analysis/stats/rest.py`; docs/model.md \"Generation and stop\").", "",
         f"**Chosen `ke_threshold` = {thr}** (kinetic energy per grain / (m g L)), rest window "
         f"{a['window']:g} s: the largest candidate whose stop keeps the apex reading (Eq. 1) within "
         f"{ch.apex_tol:g}° and the flank fit within {ch.flank_tol:g}° of the run's final readings on every "
         f"full-size trace with readings that judges it. Candidates: {', '.join(f'{c:g}' for c in a['candidates'])}.", "",
         "Rule replayed on each trace (`rest_stop`): rows where feeding has stopped (readings logged, "
         "generated count no longer rising) and the funnel is empty but for the run's `funnel_left_fraction` of "
         f"the grains fed (`in_funnel` at most that; {funnel} for the runs judged here, 0 for those made before "
         "the setting) count when `ke_norm` < threshold; the stop is the first counting row 0.05 s or more after the start of an "
         "unbroken run of counting rows. The trace has a row every 0.02 s and the run checks every "
         "0.005 s, so the real stop lies between the replayed stop row and the row before: both are "
         "judged (columns \"at stop\" and \"row before\"). Final readings and wall time: the run's "
         f"`result.json` (the runs stopped at {own}). A threshold at the run's own whose stop falls between the "
         "trace's last row and the run's end is marked \"run end\" (deviation 0 by definition); one below it "
         "is \"not judged\" by that trace (the run ended first) and left out of that candidate's verdict.", "",
         "## Full-size traces judged", ""]
    for r in a["judged"]:
        L.append(f"- `{r['name']}`: {model_of(r)}; final apex {r[rest.APEX]:.4f}°, flank "
                 f"{r[rest.FLANK]:.4f}°, wall {r['wall_time_s']:.0f} s, simulated {r['simulated_time_s']:.3f} s.")
    L += ["", "## Per candidate (worst over the traces)", "",
          "| threshold | traces meeting / judging it | all meet | max apex dev [°] | max flank dev [°] "
          "| wall saved [%] |",
          "|---|---|---|---|---|---|"]
    for _, s in ch.summary.iterrows():
        L.append(f"| {s['threshold']:g} | {s['traces_meeting']}/{s['traces_judged']} "
                 f"| {'yes' if s['all_meet'] else 'no'} "
                 f"| {s['max_apex_judged_deg']:.4f} | {s['max_flank_judged_deg']:.3f} "
                 f"| {100 * s['min_wall_saved_frac']:.1f}–{100 * s['max_wall_saved_frac']:.1f} |")
    L += ["", "## Per trace and candidate", "",
          "Deviations = reading − final reading [°], at the replayed stop row and the row before; "
          "max after = largest |deviation| from the stop row to the trace's end.", "",
          "| run | threshold | stop at | stop t [s] | apex at stop | apex row before | flank at stop "
          "| flank row before | flank max after | wall at stop [s] | wall saved [s] | saved [%] | meets |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in t.iterrows():
        verdict = "not judged" if not r["judged"] else "yes" if r["meets"] else "no"
        L.append(f"| {_short(r['run'])} | {r['threshold']:g} | {r['stop_at']} | {_n(r['stop_t_s'], '.3f')} "
                 f"| {_f(r[rest.APEX + '_dev'], 4)} | {_f(r[rest.APEX + '_dev_prev'], 4)} "
                 f"| {_f(r[rest.FLANK + '_dev'])} | {_f(r[rest.FLANK + '_dev_prev'])} "
                 f"| {_n(r[rest.FLANK + '_maxdev_after'], '.3f')} | {_n(r['stop_wall_s'], '.0f')} "
                 f"| {_n(r['wall_saved_s'], '.0f')} | {_n(100 * r['wall_saved_frac'], '.1f')} | {verdict} |")
    if len(a["extra"]):
        L += ["", "## Full-size runs without readings in their trace (older model: wall time only)", "",
              "Not judged (no angle readings while settling). Wall time the candidate would have saved [%]:", ""]
        for r in a["ke_only"]:
            L.append(f"- `{r['name']}`: {model_of(r)}; wall {r['wall_time_s']:.0f} s.")
        piv = a["extra"].pivot(index="run", columns="threshold", values="wall_saved_frac")
        cols = sorted(piv.columns, reverse=True)
        L += ["", "| run | " + " | ".join(f"{c:g}" for c in cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for run, row in piv.iterrows():
            L.append(f"| {Path(run).parent.name}/{Path(run).name} | "
                     + " | ".join(f"{100 * row[c]:.1f}" for c in cols) + " |")
    if len(a["reduced"]):
        L += ["", f"## Reduced heaps at {thr} (not full size: noted, not judged)", "",
              "`results/profile_check_old_model` (20 mm chassis, 600 grains): |deviation| [°], the worse of the stop row "
              "and the row before; its flank fit spans a few grains and swings by a degree or more between "
              "rows, so the full-size tolerance does not apply. A late slip off a small heap's apex can move it by "
              "1–2° after any threshold (a few runs here); the mean (signed) shows the bias a comparison of groups "
              "would see.", "",
              "| group | runs | stopped | apex mean (signed, at stop) | apex median | apex max | flank median "
              "| flank max | wall saved median [%] |",
              "|---|---|---|---|---|---|---|---|---|"]
        for _, g in a["reduced"].iterrows():
            L.append(f"| {g['group']} | {g['runs']} | {g['stopped']} | {g['apex_mean_signed']:+.4f} "
                     f"| {g['apex_median']:.4f} | {g['apex_max']:.4f} "
                     f"| {g['flank_median']:.3f} | {g['flank_max']:.3f} | {100 * g['saved_median']:.1f} |")
    return "\n".join(L) + "\n"


CSV_COLUMNS = ["run", "profile", "threshold", "window_s", "stopped", "stop_at", "rest_since_s", "stop_t_s",
               "stop_wall_s", "ke_norm_stop", "final_t_s", "final_wall_s", "wall_saved_s", "wall_saved_frac",
               "sim_saved_s"] + [f"{c}_{k}" for c in rest.READINGS
                                 for k in ("stop", "final", "dev", "dev_prev", "maxdev_after")] + [
               "apex_judged_deg", "flank_judged_deg", "judged", "meets"]


def csv_table(a: dict[str, Any]) -> pd.DataFrame:
    return a["table"][CSV_COLUMNS]


def funnel_held(root: Path = FUNNEL_RUNS, fraction: float = FUNNEL_FRACTION) -> tuple[pd.DataFrame, int]:
    """Runs the funnel held, and how many runs were replayed.

    Returns
    -------
    (pandas.DataFrame, int)
        One row per held run: ``run``, ``end_s`` and ``stop_s`` [s] (simulated: the run's
        end, the replayed stop), ``held_s`` [s], ``left`` (grains above the outlet at that
        stop), ``apex_dev_deg`` [deg] (apex at that stop minus final), ``wall_saved_pct``
        [%]; and the number of runs replayed.
    """
    rows, runs = [], finished_runs(root)
    for r in runs:
        tr, p = load_trace(r), r["params"]
        s = rest.rest_stop(tr, p["ke_threshold"], p["rest_window_s"], final={k: r.get(k) for k in rest.READINGS},
                           final_t_s=r["simulated_time_s"], final_wall_s=r["wall_time_s"], funnel_left=fraction)
        if not s["stopped"] or s["sim_saved_s"] <= HELD_S:
            continue
        at = tr[tr["t_s"] <= s["stop_t_s"] + 1e-9].iloc[-1]
        rows.append({"run": r["folder"].relative_to(root).as_posix(), "end_s": s["final_t_s"], "stop_s": s["stop_t_s"],
                     "held_s": s["sim_saved_s"], "left": int(at["in_funnel"]),
                     "apex_dev_deg": s[rest.APEX + "_dev"], "wall_saved_pct": 100.0 * s["wall_saved_frac"]})
    return pd.DataFrame(rows), len(runs)


def funnel_markdown(table: pd.DataFrame, replayed: int) -> str:
    """The page: command, what was replayed, the held runs."""
    head = (f"# Grains lodged in the funnel\n\nWritten by `{COMMAND}`. The rest rule with `funnel_left_fraction` "
            f"{FUNNEL_FRACTION} replayed on the traces of the {replayed} finished runs under `results/edem_rolling` "
            "(run while the rule waited for an empty funnel; rows every 0.02 s, the run's own threshold and "
            f"window). Runs it would have stopped more than {HELD_S} s earlier:\n")
    if table.empty:
        return head + "\nNone.\n"
    shown = pd.DataFrame({
        "run": table["run"], "end [s]": table["end_s"].map("{:.2f}".format),
        "stop [s]": table["stop_s"].map("{:.2f}".format), "held [s]": table["held_s"].map("{:.2f}".format),
        "grains left in the funnel": table["left"].astype(str),
        "apex at the stop − final [°]": table["apex_dev_deg"].map("{:+.2f}".format),
        "wall saved [%]": table["wall_saved_pct"].map("{:.0f}".format)})
    return head + "\n" + md_table(shown) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--print", action="store_true", help="print the Markdown, write nothing")
    args = ap.parse_args(argv)
    a = analyse()
    md, funnel = render(a), funnel_markdown(*funnel_held())
    if args.print:
        sys.stdout.write(md + "\n" + funnel)
        return 0
    write_if_changed(OUT / "rest_threshold.md", md)
    write_if_changed(OUT / "funnel_left.md", funnel)
    write_if_changed(OUT / "rest_threshold.csv", csv_table(a).to_csv(index=False, float_format="%.10g"))
    print(f"chosen ke_threshold: {a['choice'].threshold}; wrote {_rel(OUT)}/rest_threshold.md, .csv and funnel_left.md")
    return 0


if __name__ == "__main__":
    sys.exit(main())
