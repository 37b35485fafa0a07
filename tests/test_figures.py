"""Figures: each stage writes the expected, non-empty PNGs (Agg backend, see conftest.py)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from analysis import figures
from analysis.stats import rsm
from analysis.cli import main
from analysis.tables import read_table

DATA = Path(__file__).parent / "data"
PNG = b"\x89PNG\r\n\x1a\n"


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


def test_screen_pareto(tmp_path, capsys):
    written = _run(capsys, "figures", "screen", str(DATA / "paper_table3_pb_analysed.csv"),
                   "--response", "angle_deg", "--out", str(tmp_path))
    assert [p.name for p in written] == ["pareto.png"]
    _is_png(written[0])


def test_steepest(tmp_path, capsys):
    written = _run(capsys, "figures", "steepest", str(DATA / "paper_table5_steepest.csv"),
                   "--response", "angle_deg", "--measured", "28.14", "--out", str(tmp_path))
    assert [p.name for p in written] == ["steepest.png"]
    _is_png(written[0])


def test_rsm_figures_one_surface_per_kept_interaction(tmp_path, capsys):
    # The reduced model of the paper's Table 6 keeps EF and EG (paper Fig. 6 A and B), not FG.
    written = _run(capsys, "figures", "rsm", str(DATA / "paper_table6_bbd_analysed.csv"), "--response",
                   "angle_deg", "--factors", "E,F,G", "--target", "28.14", "--out", str(tmp_path))
    names = [p.name for p in written]
    assert names == ["surface_E_F.png", "surface_E_G.png", "pred_vs_actual.png", "residuals.png",
                     "target_trace.png"]
    for p in written:
        _is_png(p)


def test_rsm_without_target_has_no_trace(tmp_path, capsys):
    names = [p.name for p in _run(capsys, "figures", "rsm", str(DATA / "paper_table6_bbd.csv"), "--response",
                                  "angle_deg", "--factors", "E,F,G", "--out", str(tmp_path))]
    assert "target_trace.png" not in names and "surface_F_G.png" not in names


def test_pareto_uses_lenth_without_error_df(tmp_path):
    from analysis.stats import screening

    t = read_table(DATA / "paper_table3_pb_analysed.csv")
    r = screening.screen(t, "angle_deg", factors=list("ABCDEFGHJKL"), dummies=[])
    _is_png(figures.pareto(r, tmp_path / "p.png"))


@pytest.mark.parametrize("k", [4])
def test_surfaces_and_trace_for_four_factors(tmp_path, k):
    import pyDOE3

    x = pyDOE3.bbdesign(k, center=3)
    rng = np.random.default_rng(5)
    y = 20 + x @ np.arange(1, k + 1) + 1.5 * x[:, 0] * x[:, 1] + rng.normal(0, 0.1, len(x))
    coding = rsm.Coding(tuple("ABCD"[:k]), np.zeros(k), np.ones(k))
    fit = rsm.backward_eliminate(rsm.fit_model(x, y, rsm.full_quadratic_terms(k), coding))
    _is_png(figures.surface(fit, 0, 1, "y", tmp_path / "s.png"))
    opt = rsm.solve_target(fit, 21.0)
    _is_png(figures.target_trace(fit, opt, tmp_path / "t.png"))


def test_heap_figure_from_a_committed_run(tmp_path, capsys):
    run = Path(__file__).resolve().parents[1] / "results" / "yade_test" / "reduced_heap"
    (written,) = _run(capsys, "figures", "heap", str(run), "--out", str(tmp_path))
    assert written.name == "heap.png"
    _is_png(written)


def test_heap_figure_rejects_a_folder_without_a_run(tmp_path, capsys):
    assert main(["figures", "heap", str(tmp_path), "--out", str(tmp_path)]) == 2
    assert "not a finished run folder" in capsys.readouterr().err
