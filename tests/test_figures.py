"""Figures: each stage writes the expected PNGs, and each shows what its data say.

Every figure is caught as it is saved (``drawn`` wraps ``analysis.figures.save_figure``) and
its axes are read back: bar order and lengths, points, lines, axis ranges, against values
computed here from the table the figure was drawn from (numpy by hand, the paper's tables and
Eq. 5) -- not against the plotting code's own numbers. Agg backend, see conftest.py.
"""
from __future__ import annotations

import csv
import json
from itertools import combinations
from pathlib import Path

import matplotlib.colors
import numpy as np
import pandas as pd
import pytest
from PIL import Image

from analysis import figures
from analysis.stats import rsm
from analysis.cli import main
from analysis.tables import read_table
from tests.hand_stats import T975, t_upper_quantile

DATA = Path(__file__).parent / "data"
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def drawn(monkeypatch) -> dict:
    """{PNG name: the matplotlib Figure saved under it}, for the figures written during the test."""
    kept: dict = {}
    real = figures.save_figure

    def keep(fig, path):
        kept[Path(path).name] = fig
        return real(fig, path)

    monkeypatch.setattr(figures, "save_figure", keep)
    return kept


def _eq5(e, f, g):
    """Source: paper, Eq. (5), actual units (the reduced model of Table 6)."""
    return -14.25 + 37.88 * e + 133.56 * f + 7.25 * g + 72.50 * e * f + 175.83 * e * g - 66.69 * e**2 - 173.86 * f**2


def _pb_effects(t, columns):
    """Effect = mean(y | +1) − mean(y | −1) over the factorial runs, by hand."""
    fac = t[(t[columns] != 0).any(axis=1)]
    y = fac["angle_deg"].to_numpy()
    return {c: y[fac[c].to_numpy() > 0].mean() - y[fac[c].to_numpy() < 0].mean() for c in columns}


def _reduced_fit_by_hand(t):
    """Table 8's model (E, F, G, EF, EG, E², F²) by numpy least squares in coded units:
    (fitted, residuals, hat diagonal, MS_resid, parameters)."""
    x = {s: (t[s] - (t[s].min() + t[s].max()) / 2) / ((t[s].max() - t[s].min()) / 2) for s in "EFG"}
    X = np.column_stack([np.ones(len(t)), x["E"], x["F"], x["G"], x["E"] * x["F"], x["E"] * x["G"],
                         x["E"] ** 2, x["F"] ** 2])
    y = t["angle_deg"].to_numpy(float)
    H = X @ np.linalg.solve(X.T @ X, X.T)
    fitted = H @ y
    e = y - fitted
    p = X.shape[1]
    return fitted, e, np.diag(H), float(e @ e) / (len(y) - p), p


def _run(capsys, *args: str) -> list[Path]:
    assert main([*args, "--json"]) == 0
    return [Path(p) for p in json.loads(capsys.readouterr().out)["written"]]


def _is_png(path: Path, min_px: int = 300) -> None:
    assert path.read_bytes()[:8] == PNG, path
    with Image.open(path) as im:
        w, h = im.size
        assert w >= min_px and h >= 200
        # not blank: more than a handful of distinct colours
        assert len(np.unique(np.asarray(im.convert("L")))) > 10


def test_screen_pareto(tmp_path, capsys, drawn):
    written = _run(capsys, "figures", "screen", str(DATA / "paper_table3_pb_analysed.csv"),
                   "--response", "angle_deg", "--out", str(tmp_path))
    assert [p.name for p in written] == ["pareto.png"]
    _is_png(written[0])
    # By hand from Table 3 (as analysed): t = effect / √(4·MS_E/12), MS_E the mean dummy SS (3 df).
    t = pd.read_csv(DATA / "paper_table3_pb_analysed.csv")
    eff = _pb_effects(t, list("ABCDEFGHJKL"))
    se = np.sqrt(4 * np.mean([12 * eff[d] ** 2 / 4 for d in "JKL"]) / 12)
    ax = drawn["pareto.png"].axes[0]
    labels = [x.get_text() for x in ax.get_yticklabels()]
    # bottom to top by |t|: the paper's Table 4 ranks read upwards (A 8 ... E 1)
    assert labels == sorted("ABCDEFGH", key=lambda s: abs(eff[s])) == list("ABCDHFGE")
    bars = sorted(ax.patches, key=lambda b: b.get_y())
    np.testing.assert_allclose([b.get_width() for b in bars], [abs(eff[s]) / se for s in labels], rtol=1e-9)
    red, blue = matplotlib.colors.to_rgba("tab:red"), matplotlib.colors.to_rgba("tab:blue")
    assert [b.get_facecolor() for b in bars] == [red if eff[s] > 0 else blue for s in labels]
    (limit,) = [ln.get_xdata()[0] for ln in ax.lines]  # the one vertical line: t(0.975, 3 df)
    assert limit == pytest.approx(T975[3], abs=5e-4)
    assert [s for s, b in zip(labels, bars) if b.get_width() > limit] == ["G", "E"]  # as the screening says
    assert ax.get_xlim()[1] >= max(b.get_width() for b in bars)


def test_steepest(tmp_path, capsys, drawn):
    written = _run(capsys, "figures", "steepest", str(DATA / "paper_table5_steepest.csv"),
                   "--response", "angle_deg", "--measured", "28.14", "--out", str(tmp_path))
    assert [p.name for p in written] == ["steepest.png"]
    _is_png(written[0])
    table5 = pd.read_csv(DATA / "paper_table5_steepest.csv")
    ax, twin = drawn["steepest.png"].axes
    angle, measured = ax.lines
    np.testing.assert_array_equal(angle.get_xdata(), [1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(angle.get_ydata(), table5["angle_deg"])
    assert list(measured.get_ydata()) == [28.14, 28.14]
    (rel,) = twin.lines
    np.testing.assert_array_equal(rel.get_xdata(), [1, 2, 3, 4, 5, 6])
    # Table 5's printed relative errors (from unrounded angles: within 0.02 points, PAPER_CHECK.md)
    np.testing.assert_allclose(rel.get_ydata(), table5["relative_error_pct"], atol=0.02)
    (note,) = twin.texts
    assert note.get_text() == "min" and note.xy[0] == 2  # the paper's best step
    for a, data in ((ax, table5["angle_deg"]), (twin, rel.get_ydata())):
        lo, hi = a.get_ylim()
        assert lo <= min(data) and max(data) <= hi


def test_rsm_figures_one_surface_per_kept_interaction(tmp_path, capsys, drawn):
    # The reduced model of the paper's Table 6 keeps EF and EG (paper Fig. 6 A and B), not FG.
    written = _run(capsys, "figures", "rsm", str(DATA / "paper_table6_bbd_analysed.csv"), "--response",
                   "angle_deg", "--factors", "E,F,G", "--target", "28.14", "--out", str(tmp_path))
    names = [p.name for p in written]
    assert names == ["surface_E_F.png", "surface_E_G.png", "pred_vs_actual.png", "residuals.png",
                     "target_trace.png"]
    for p in written:
        _is_png(p)
    t = pd.read_csv(DATA / "paper_table6_bbd_analysed.csv")
    ranges = {s: (t[s].min(), t[s].max()) for s in "EFG"}  # E 0.20-0.40, F 0.31-0.45, G 0.04-0.10
    centre = {s: sum(r) / 2 for s, r in ranges.items()}

    # Surfaces (paper Fig. 6): the contour panel spans the two factors' ranges, the third at its
    # centre; its filled levels bracket Eq. (5) over that rectangle (the fit and Eq. 5 agree within 0.002°).
    for (i, j), other in ((("E", "F"), "G"), (("E", "G"), "F")):
        fig = drawn[f"surface_{i}_{j}.png"]
        assert fig.get_suptitle() == f"{i}{j} interaction ({other}={centre[other]:.4g})"
        contour = fig.axes[1]
        assert contour.get_xlim() == pytest.approx(ranges[i]) and contour.get_ylim() == pytest.approx(ranges[j])
        assert (contour.get_xlabel(), contour.get_ylabel()) == (i, j)
        gi, gj = np.meshgrid(np.linspace(*ranges[i], 41), np.linspace(*ranges[j], 41), indexing="ij")
        z = _eq5(**{i.lower(): gi, j.lower(): gj, other.lower(): centre[other]})
        levels = contour.collections[0].levels
        assert levels[0] <= z.min() + 0.002 and z.min() - 0.002 < levels[1]
        assert levels[-2] < z.max() + 0.002 and z.max() - 0.002 <= levels[-1]

    # Predicted vs actual: 15 points, actual = Table 6, predicted = the hand fit of Table 8's model.
    fitted, resid, h, mse, p = _reduced_fit_by_hand(t)
    ax = drawn["pred_vs_actual.png"].axes[0]
    (points,) = ax.collections
    np.testing.assert_allclose(points.get_offsets(), np.column_stack([t["angle_deg"], fitted]), atol=1e-9)
    assert [a.get_text() for a in ax.texts] == [str(r) for r in t["run_id"]]

    # Residuals: the normal plot's 15 sorted residuals, residuals vs predicted, externally
    # studentized residuals and Cook's distances by their definitions:
    # t_i = e_i / √(MS_(i) (1 − h_i)), MS_(i) = (SSE − e_i²/(1 − h_i)) / (n − p − 1);
    # D_i = e_i² h_i / (p MS (1 − h_i)²).
    normal, vs_pred, outliers, cook = drawn["residuals.png"].axes
    np.testing.assert_allclose(normal.lines[0].get_ydata(), np.sort(resid), atol=1e-9)
    np.testing.assert_allclose(vs_pred.collections[0].get_offsets(), np.column_stack([fitted, resid]), atol=1e-9)
    n = len(t)
    ms_i = (resid @ resid - resid**2 / (1 - h)) / (n - p - 1)
    np.testing.assert_allclose(outliers.lines[0].get_ydata(), resid / np.sqrt(ms_i * (1 - h)), rtol=1e-7)
    np.testing.assert_allclose([b.get_height() for b in cook.patches], resid**2 * h / (p * mse * (1 - h) ** 2),
                               rtol=1e-7)
    assert [x.get_text() for x in cook.get_xticklabels()] == [str(r) for r in t["run_id"]]

    # Target trace: one panel per factor pair, each on the two factors' ranges, with the chosen
    # point on Eq. (5)'s 28.14° surface (within 0.01°: Eq. 5 is the fit to 2 decimals).
    panels = drawn["target_trace.png"].axes
    assert len(panels) == 3
    star = {}
    for ax, (i, j) in zip(panels, (("E", "F"), ("E", "G"), ("F", "G"))):
        assert ax.get_xlim() == pytest.approx(ranges[i]) and ax.get_ylim() == pytest.approx(ranges[j])
        (chosen,) = [ln for ln in ax.lines if ln.get_marker() == "*"]
        star.setdefault(i, chosen.get_xdata()[0])
        star.setdefault(j, chosen.get_ydata()[0])
        assert star[i] == chosen.get_xdata()[0] and star[j] == chosen.get_ydata()[0]
        assert len(ax.collections) >= 2  # the iso-lines at the third factor's levels that reach 28.14
    assert _eq5(star["E"], star["F"], star["G"]) == pytest.approx(28.14, abs=0.01)
    assert all(ranges[s][0] <= star[s] <= ranges[s][1] for s in "EFG")


def test_rsm_without_target_has_no_trace(tmp_path, capsys):
    names = [p.name for p in _run(capsys, "figures", "rsm", str(DATA / "paper_table6_bbd.csv"), "--response",
                                  "angle_deg", "--factors", "E,F,G", "--out", str(tmp_path))]
    assert "target_trace.png" not in names and "surface_F_G.png" not in names


def test_pareto_uses_lenth_without_error_df(tmp_path, drawn):
    from analysis.stats import screening

    t = read_table(DATA / "paper_table3_pb_analysed.csv")
    r = screening.screen(t, "angle_deg", factors=list("ABCDEFGHJKL"), dummies=[])
    _is_png(figures.pareto(r, tmp_path / "p.png"))
    # By hand (Lenth 1989): s0 = 1.5·median|e|, PSE = 1.5·median of the |e| < 2.5·s0, d = m/3;
    # the bars are |e|/PSE, the limit t(0.975; 11/3) from tests/hand_stats.py.
    eff = _pb_effects(pd.read_csv(DATA / "paper_table3_pb_analysed.csv"), list("ABCDEFGHJKL"))
    a = np.abs(list(eff.values()))
    s0 = 1.5 * np.median(a)
    pse = 1.5 * np.median(a[a < 2.5 * s0])
    ax = drawn["p.png"].axes[0]
    labels = [x.get_text() for x in ax.get_yticklabels()]
    assert labels == sorted(eff, key=lambda s: abs(eff[s]))
    bars = sorted(ax.patches, key=lambda b: b.get_y())
    np.testing.assert_allclose([b.get_width() for b in bars], [abs(eff[s]) / pse for s in labels], rtol=1e-9)
    (limit,) = [ln.get_xdata()[0] for ln in ax.lines]
    assert limit == pytest.approx(t_upper_quantile(0.025, 11 / 3), rel=1e-6)
    assert "Lenth PSE" in ax.get_xlabel()


@pytest.mark.parametrize("k", [4])
def test_surfaces_and_trace_for_four_factors(tmp_path, k, drawn):
    import pyDOE3

    x = pyDOE3.bbdesign(k, center=3)
    rng = np.random.default_rng(5)
    y = 20 + x @ np.arange(1, k + 1) + 1.5 * x[:, 0] * x[:, 1] + rng.normal(0, 0.1, len(x))
    coding = rsm.Coding(tuple("ABCD"[:k]), np.zeros(k), np.ones(k))
    fit = rsm.backward_eliminate(rsm.fit_model(x, y, rsm.full_quadratic_terms(k), coding))
    _is_png(figures.surface(fit, 0, 1, "y", tmp_path / "s.png"))
    opt = rsm.solve_target(fit, 21.0)
    _is_png(figures.target_trace(fit, opt, tmp_path / "t.png"))
    # coded factors 0 ± 1: the surface spans -1..1 on A and B; the trace has one panel per pair (6)
    contour = drawn["s.png"].axes[1]
    assert contour.get_xlim() == pytest.approx((-1, 1)) and contour.get_ylim() == pytest.approx((-1, 1))
    panels = drawn["t.png"].axes
    assert len(panels) == k * (k - 1) // 2 == 6
    assert [(ax.get_xlabel(), ax.get_ylabel()) for ax in panels] == list(combinations("ABCD", 2))
    assert all(ax.get_xlim() == pytest.approx((-1, 1)) for ax in panels)


def test_heap_figure_from_a_committed_run(tmp_path, capsys, drawn):
    run = Path(__file__).resolve().parents[1] / "results" / "yade_test" / "reduced_heap"
    (written,) = _run(capsys, "figures", "heap", str(run), "--out", str(tmp_path))
    assert written.name == "heap.png"
    _is_png(written)
    # By hand from heap.csv and result.json: the grains on the chassis (top below the outlet,
    # within the chassis radius) are the points of both views -- as many as result.json counts.
    res = json.loads((run / "result.json").read_text())
    with (run / "heap.csv").open(newline="") as fh:
        rows = [(float(r["x_m"]) * 1e3, float(r["y_m"]) * 1e3, float(r["top_z_m"]) * 1e3) for r in csv.DictReader(fh)]
    radius = res["params"]["chassis_diameter"] / 2 * 1e3
    on = [(x, y, z) for x, y, z in rows if z < res["params"]["outlet_height"] * 1e3 and np.hypot(x, y) <= radius]
    assert len(on) == res["grains_on_chassis"]
    side, above = drawn["heap.png"].axes[:2]
    np.testing.assert_allclose(side.collections[0].get_offsets(),
                               [(np.sign(x) * np.hypot(x, y), z) for x, y, z in on], atol=1e-9)
    np.testing.assert_allclose(above.collections[0].get_offsets(), [(x, y) for x, y, _ in on], atol=1e-9)
    assert side.get_xlim() == pytest.approx((-1.05 * radius, 1.05 * radius))
    # the two cones: apex at radius·tan(angle) over the axis, for Eq. (1)'s angle and the target 28.14°
    apexes = sorted(ln.get_ydata()[1] for ln in side.lines if len(ln.get_ydata()) == 3)
    expected = sorted(radius * np.tan(np.radians(a)) for a in (res["angle_height_deg"], 28.14))
    assert apexes == pytest.approx(expected)
    assert f"{len(on)} grains on the chassis" in drawn["heap.png"].get_suptitle()


def test_heap_figure_rejects_a_folder_without_a_run(tmp_path, capsys):
    assert main(["figures", "heap", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "not a finished run folder" in capsys.readouterr().err
