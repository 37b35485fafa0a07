"""The committed ``results/report.md`` is the one its committed results give.

The report includes files written by hand (``results/model_error/cause.md``,
``bench.md``) and tables from each stage's outputs; editing one of them without
``python -m analysis stage report --results results`` leaves a report that says something
else (it happened once: cause.md had 2 + 2 runs, the report still 2 + 1). Only the
line's time stamp may differ. Pure Python, no simulation.

That comparison is with the code's own regeneration, so the tests after it recompute the
numbers independently from the committed run tables: ``results/model_error/summary.json``
and the report's model-error and fidelity tables against the ``responses.csv`` files.
"""
from __future__ import annotations

import csv
import difflib
import json
import math
import re
from pathlib import Path

import pytest

from analysis.paths import RESULTS
from analysis.report import build_report
from tests.hand_stats import T975, t_quantile_975, t_two_sided_p
from tests.mdtables import by, table_after

STAMP = re.compile(r"on \d{4}-\d\d-\d\d \d\d:\d\d UTC")


def test_committed_report_is_regenerated() -> None:
    committed = STAMP.sub("on DATE", (RESULTS / "report.md").read_text(encoding="utf-8"))
    rebuilt = STAMP.sub("on DATE", build_report(RESULTS))
    diff = "".join(difflib.unified_diff(committed.splitlines(True), rebuilt.splitlines(True),
                                        "results/report.md", "rebuilt", n=1))
    assert not diff, "results/report.md is stale; run `python -m analysis stage report --results results`:\n" + diff[:3000]


# ---------------------------------------------------------------- independent checks
# The test above compares the report with the code's own regeneration; a wrong formula would
# pass it. The tests below recompute the report's and summary.json's numbers from the committed
# run tables (responses.csv, read with the csv module) by hand: means, sds, t intervals with
# printed t-table quantiles or the Simpson t of tests/hand_stats.py, cell-mean contrasts.

TARGET = 28.14  # the measured repose angle (paper; doe_tables/measured.csv)
ME = RESULTS / "model_error"
FULL, REDUCED = ("measured", "extended"), ("measured", "extended", "shape_only", "inputs_only")


def ok_runs(path: Path) -> list[dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return [r for r in csv.DictReader(fh) if r["status"] == "ok"]


def angles(path: Path, column: str = "angle_height_deg") -> list[float]:
    return [float(r[column]) for r in ok_runs(path) if r[column] not in ("", "nan")]


def mean(x: list[float]) -> float:
    return sum(x) / len(x)


def sd(x: list[float]) -> float:
    m = mean(x)
    return math.sqrt(sum((v - m) ** 2 for v in x) / (len(x) - 1))


def median(x: list[float]) -> float:
    s, n = sorted(x), len(x)
    return s[n // 2] if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2


def welch(a: list[float], b: list[float]) -> tuple[float, float, float, float]:
    """(mean b − mean a, half width of the 95 % interval, Welch–Satterthwaite dof, two-sided p)."""
    va, vb = sd(a) ** 2 / len(a), sd(b) ** 2 / len(b)
    dof = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    diff, se = mean(b) - mean(a), math.sqrt(va + vb)
    return diff, t_quantile_975(dof) * se, dof, t_two_sided_p(diff / se, dof)


def close(cell: str, value: float, decimals: int = 2, slack: float = 0.0) -> bool:
    """A report cell printed to ``decimals`` places equals ``value`` (half a unit of the last digit,
    plus ``slack`` for the rounding of a printed t quantile in ``value``)."""
    return abs(float(cell.replace("°", "").replace("+", "")) - value) <= 0.5 * 10**-decimals + slack + 1e-9


def runs_of(variant: str, heap: str) -> Path:
    return (ME / variant if heap == "full" else ME / "reduced" / variant) / "responses.csv"


@pytest.fixture(scope="module")
def summary() -> dict:
    return json.loads((ME / "summary.json").read_text(encoding="utf-8"))


@pytest.mark.parametrize("heap, variant", [("full", v) for v in FULL] + [("reduced", v) for v in REDUCED])
def test_summary_json_agrees_with_the_run_tables(summary, heap, variant):
    a = angles(runs_of(variant, heap))
    s = (summary if heap == "full" else summary["reduced"])["variants"][variant]
    assert s["n"] == len(a) >= 3
    assert s["angles_deg"] == pytest.approx(a, rel=1e-12)
    m, d = mean(a), sd(a)
    assert s["mean_deg"] == pytest.approx(m, rel=1e-12) and s["sd_deg"] == pytest.approx(d, rel=1e-10)
    half = T975[len(a) - 1] * d / math.sqrt(len(a))  # printed t quantile, 3 decimals
    assert s["ci95_deg"] == pytest.approx([m - half, m + half], abs=5e-4 * d / math.sqrt(len(a)))
    if heap == "full":
        assert s["error_deg"] == pytest.approx(m - TARGET, rel=1e-10)
        assert s["error_pct"] == pytest.approx(100 * (m - TARGET) / TARGET, rel=1e-10)
    else:
        assert "error_deg" not in s  # the reduced heap has no measured angle
    flanks = angles(runs_of(variant, heap), "angle_profile_deg")
    assert s["flanks"]["n"] == len(flanks) and s["flanks"]["mean_deg"] == pytest.approx(mean(flanks), rel=1e-12)
    walls = [float(r["wall_time_s"]) for r in ok_runs(runs_of(variant, heap))]
    assert s["wall_time_s_median"] == pytest.approx(median(walls), rel=1e-12)


def test_summary_json_gain_and_shifts_agree_with_the_run_tables(summary):
    a, b = angles(runs_of("measured", "full")), angles(runs_of("extended", "full"))
    g = summary["gain"]
    assert g["abs_error_before_deg"] == pytest.approx(abs(mean(a) - TARGET), rel=1e-10)
    assert g["abs_error_after_deg"] == pytest.approx(abs(mean(b) - TARGET), rel=1e-10)
    diff, half, _, p = welch(a, b)
    assert g["mean_shift_deg"] == pytest.approx(diff, rel=1e-10)
    assert g["mean_shift_ci95_deg"] == pytest.approx([diff - half, diff + half], abs=1e-6)
    assert g["welch_p"] == pytest.approx(p, abs=1e-8)
    # pooled: one variance over both variants, na + nb - 2 df, printed t quantile
    df = len(a) + len(b) - 2
    s = math.sqrt(((len(a) - 1) * sd(a) ** 2 + (len(b) - 1) * sd(b) ** 2) / df)
    half = T975[df] * s * math.sqrt(1 / len(a) + 1 / len(b))
    assert g["pooled"]["df"] == df and g["pooled"]["sd_deg"] == pytest.approx(s, rel=1e-10)
    assert g["pooled"]["mean_shift_ci95_deg"] == pytest.approx([diff - half, diff + half], abs=1e-3)
    base = angles(runs_of("measured", "reduced"))
    for variant in REDUCED[1:]:
        diff, half, _, p = welch(base, angles(runs_of(variant, "reduced")))
        got = summary["reduced"]["shifts"][variant]
        assert got["mean_shift_deg"] == pytest.approx(diff, rel=1e-10)
        assert got["mean_shift_ci95_deg"] == pytest.approx([diff - half, diff + half], abs=1e-6)
        assert got["welch_p"] == pytest.approx(p, rel=1e-5, abs=1e-12)


def _parts() -> dict:
    """The reduced heap's 2 x 2 by hand: with 0/1 codes the OLS coefficients are cell-mean contrasts."""
    cells = {v: angles(runs_of(v, "reduced")) for v in REDUCED}
    m = {v: mean(x) for v, x in cells.items()}
    n_all = sum(len(x) for x in cells.values())
    df = n_all - 4
    s = math.sqrt(sum((len(x) - 1) * sd(x) ** 2 for x in cells.values()) / df)
    inv = {v: 1 / len(x) for v, x in cells.items()}
    terms = {"shape": (m["shape_only"] - m["measured"], inv["shape_only"] + inv["measured"]),
             "inputs": (m["inputs_only"] - m["measured"], inv["inputs_only"] + inv["measured"]),
             "shape:inputs": (m["extended"] - m["shape_only"] - m["inputs_only"] + m["measured"], sum(inv.values()))}
    return {"df": df, "s": s, "terms": {t: (e, s * math.sqrt(w)) for t, (e, w) in terms.items()}}


def test_summary_json_two_by_two_is_the_cell_mean_contrasts(summary):
    parts, got = _parts(), summary["reduced"]["parts"]
    assert got["df_resid"] == parts["df"] == 44 and got["residual_sd_deg"] == pytest.approx(parts["s"], rel=1e-10)
    for term, (effect, se) in parts["terms"].items():
        t = got["terms"][term]
        assert t["effect_deg"] == pytest.approx(effect, abs=1e-10)
        assert t["ci95_deg"] == pytest.approx([effect - T975[44] * se, effect + T975[44] * se], abs=5e-4 * se)
        assert t["p_value"] == pytest.approx(t_two_sided_p(effect / se, 44), rel=1e-5, abs=1e-12)


@pytest.fixture(scope="module")
def report() -> str:
    return (RESULTS / "report.md").read_text(encoding="utf-8")


def test_report_model_error_tables_agree_with_the_run_tables(report):
    for heap, marker, variants in (("full", "The measured repose angle against the simulated one", FULL),
                                   ("reduced", "The same comparison on the reduced heap", REDUCED)):
        rows = by(table_after(report, marker), "variant")
        assert list(rows) == list(variants)
        for v in variants:
            a, r = angles(runs_of(v, heap)), rows[v]
            m, d = mean(a), sd(a)
            half = T975[len(a) - 1] * d / math.sqrt(len(a))
            lo, hi = r["95 % CI of the mean"].split(" to ")
            assert int(r["runs"]) == len(a)
            assert close(r["simulated mean [°]"], m) and close(r["sd [°]"], d), (heap, v)
            slack = 5e-4 * d / math.sqrt(len(a))  # the t table's 3 decimals
            assert close(lo, m - half, slack=slack) and close(hi, m + half, slack=slack), (heap, v)
            walls = [float(x["wall_time_s"]) for x in ok_runs(runs_of(v, heap))]
            assert close(r["wall median [s]"], median(walls), 0)
            if heap == "full":
                assert close(r["measured [°]"], TARGET) and close(r["error [°]"], m - TARGET)
                assert close(r["error [%]"], 100 * (m - TARGET) / TARGET, 1)
    a, b = angles(runs_of("measured", "full")), angles(runs_of("extended", "full"))
    diff, half, _, p = welch(a, b)
    num = r"([-+]?[0-9.]+(?:e-?[0-9]+)?)"
    m = re.search(rf"Gain of the extension: \|error\| {num}° → {num}° \(reduction {num}°\); mean shift {num}°, "
                  rf"Welch 95 % CI {num} to {num}°, p = {num};", report)
    assert m, "the gain sentence of the model-error section"
    before, after, reduction, shift, lo, hi, p_cell = m.groups()
    assert close(before, abs(mean(a) - TARGET)) and close(after, abs(mean(b) - TARGET))
    assert close(reduction, abs(mean(a) - TARGET) - abs(mean(b) - TARGET)) and close(shift, diff)
    assert close(lo, diff - half) and close(hi, diff + half)
    assert float(p_cell) == pytest.approx(p, rel=5e-3)  # 3 significant digits


def test_report_two_by_two_table_agrees_with_the_run_tables(report):
    parts = _parts()
    assert f"residual sd {parts['s']:.2f}°, {parts['df']} degrees of freedom" in report
    rows = by(table_after(report, "The 2 × 2 of grain and inputs"), "term")
    assert list(rows) == list(parts["terms"])
    for term, (effect, se) in parts["terms"].items():
        r = rows[term]
        lo, hi = r["95 % CI"].split(" to ")
        slack = 5e-4 * se  # the t table's 3 decimals
        assert close(r["effect [°]"], effect)
        assert close(lo, effect - T975[44] * se, slack=slack) and close(hi, effect + T975[44] * se, slack=slack)
        assert float(r["p"]) == pytest.approx(t_two_sided_p(effect / se, 44), rel=5e-3)  # 3 significant digits


@pytest.mark.parametrize("study, reference", [("modulus", "E390MPa"), ("timestep", "dt0.20")])
def test_report_fidelity_tables_agree_with_the_run_tables(report, study, reference):
    """Each group's runs under results/fidelity/<study>/<group>/responses.csv, points by run_id prefix,
    the difference paired by seed (run_id suffix _sK) with a t interval on the paired differences."""
    rows = by(table_after(report, f"### `{study}`"), "point", "group")
    folder = RESULTS / "fidelity" / study

    def runs(group: str, point: str) -> dict[str, float]:
        return {r["run_id"].split("_", 1)[1]: float(r["angle_height_deg"])
                for r in ok_runs(folder / group / "responses.csv") if r["run_id"].startswith(point + "_")}

    for (point, group), r in rows.items():
        x = runs(group, point)
        assert int(r["runs"]) == len(x)
        assert close(r["angle mean [°]"], mean(list(x.values()))) and close(r["sd [°]"], sd(list(x.values())))
        assert (r["reference"] == "yes") == (group == reference)
        ref = runs(reference, point)
        d = [x[k] - ref[k] for k in x if k in ref]
        assert close(r["difference [°]"], mean(d))
        if group != reference:
            se = sd(d) / math.sqrt(len(d))
            assert close(r["95 % CI ± [°]"], T975[len(d) - 1] * se, slack=5e-4 * se), (point, group)
