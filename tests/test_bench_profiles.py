"""The paper-versus-fast benchmark's bookkeeping on hand-made run folders (no YADE).

The run folders are written by the test (stand-ins for real runs, by design): the
projection of an unfinished paper run must come out as computed by hand.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks import bench_profiles as B
from tests.yaderun import MIDDLE


def fast_run(folder: Path, wall_per_s: float, t_end: float, seed: int) -> None:
    folder.mkdir(parents=True)
    rows = [(round(0.02 * k, 5), 0.02 * k * wall_per_s) for k in range(int(t_end / 0.02) + 1)]
    (folder / "trace.csv").write_text("t_s,step,wall_s\n" + "".join(f"{t},{i},{w}\n" for i, (t, w) in enumerate(rows)))
    res = {"status": "ok", "profile": "fast", "params": dict(MIDDLE, seed=seed), "steps": 1000,
           "wall_time_s": rows[-1][1], "simulated_time_s": t_end, "grains_generated": 4000,
           "grains_on_chassis": 3000, "peak_memory_mb": 300.0, "angle_height_deg": 28.0 + seed}
    (folder / "result.json").write_text(json.dumps(res))


def test_unfinished_paper_run_is_projected_from_its_cost_ratio(tmp_path: Path) -> None:
    fast_run(tmp_path / "fast" / "a", 100.0, 1.0, 1)  # 100 s of wall per simulated second
    fast_run(tmp_path / "fast" / "b", 120.0, 1.2, 2)
    paper = tmp_path / "paper"
    paper.mkdir()
    (paper / "params.json").write_text(json.dumps({"params": dict(MIDDLE, seed=9)}))
    # logged every 0.1 s, ten times the cost of run a; the 0.3 s line comes twice (a resume)
    lines = [f"[10:00:00] t = {0.1 * k:.3f} s  step {k}  wall {1000.0 * 0.1 * k:.0f} s  generated 1"
             for k in range(1, 6)]
    lines.insert(3, "[10:00:00] t = 0.300 s  step 3  wall 300 s  generated 1")
    (paper / "yade.log").write_text("\n".join(lines) + "\n")
    fast = B.finished_runs(tmp_path / "fast")
    out = B.compare(fast, paper)
    # run a: ratio 10, 50 s left after 0.5 s -> 500 + 500; run b: ratio 10/1.2, 84 s left -> 1200
    assert out["paper"]["projected"]
    assert out["paper"]["wall_time_range_s"] == pytest.approx([1000.0, 1200.0])
    assert out["paper"]["wall_time_s"] == pytest.approx(1100.0)
    assert out["fast"]["wall_time_s"] == pytest.approx(122.0)
    assert out["ratio_paper_over_fast"]["wall_time"] == pytest.approx(1100.0 / 122.0)


def test_runs_at_different_points_are_refused(tmp_path: Path) -> None:
    fast_run(tmp_path / "a", 100.0, 1.0, 1)
    fast_run(tmp_path / "b", 100.0, 1.0, 2)
    res = json.loads((tmp_path / "b" / "result.json").read_text())
    res["params"]["mu_s_qq"] = 0.3
    (tmp_path / "b" / "result.json").write_text(json.dumps(res))
    with pytest.raises(ValueError, match="parameter points"):
        B.compare(B.finished_runs(tmp_path), tmp_path)
