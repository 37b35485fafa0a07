"""The outlet-height comparison (``benchmarks/outlet_height.py``; docs/model.md "Profiles").

Run folders written by hand, with an effect planted: each seed's angle 2.0° lower at 12 mm
than at 10 mm, so the paired difference is -2.0 with no spread; a failed run and a group
found at one height only are left out.
"""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmarks import outlet_height as B


def _run(root: Path, group: str, run_id: str, angle: float, heap_mm: float, in_funnel: int,
         status: str = "ok") -> None:
    folder = root / "profile" / group / run_id
    folder.mkdir(parents=True)
    (folder / "result.json").write_text(json.dumps({"status": status, "angle_height_deg": angle,
                                                    "heap_height_mm": heap_mm, "grains_in_funnel": in_funnel}))


def test_the_planted_change_and_the_outlet_contacts_are_found(tmp_path: Path) -> None:
    ten, twelve = tmp_path / "ten", tmp_path / "twelve"
    for seed, angle in ((1, 45.0), (2, 44.0), (3, 47.0)):
        _run(ten, "fast", f"high_s{seed}", angle, 10.2, 3 if seed != 2 else 0)
        _run(twelve, "fast", f"high_s{seed}", angle - 2.0, 8.5, 0)
        _run(ten, "fast", f"low_s{seed}", 19.0 + seed, 3.5, 0)
        _run(twelve, "fast", f"low_s{seed}", 17.0 + seed, 2.9, 0)
    _run(twelve, "fast", "high_s4", 30.0, 5.0, 0, status="failed")  # not finished: left out
    _run(ten, "mid", "high_s1", 46.0, 10.1, 2)  # no 12 mm run of `mid` yet: no row
    table = B.table({10: B.finished(ten), 12: B.finished(twelve)}).set_index(["point", "group", "outlet [mm]"])
    assert set(table.index.get_level_values("group")) == {"fast"}
    high12, high10 = table.loc[("high", "fast", 12)], table.loc[("high", "fast", 10)]
    assert high12["12 − 10 mm, paired [°]"] == pytest.approx(-2.0)
    assert high12["95 % CI ± [°]"] == pytest.approx(0.0, abs=1e-12)
    assert (high12["runs"], high12["pairs"]) == (3, 3)
    assert high10["runs with grains above the outlet"] == 2 and high12["runs with grains above the outlet"] == 0
    assert high10["heap max [mm]"] == pytest.approx(10.2)
    assert table.loc[("low", "fast", 12), "12 − 10 mm, paired [°]"] == pytest.approx(-2.0)


def test_no_runs_at_both_heights_say_so_instead_of_an_empty_table(tmp_path: Path) -> None:
    ten, twelve = tmp_path / "ten", tmp_path / "twelve"
    _run(ten, "mid", "high_s1", 46.0, 10.1, 2)  # a group at one height only
    text = B.markdown(B.table({10: B.finished(ten), 12: B.finished(twelve)}))
    assert "No group has finished runs at both outlet heights yet." in text and "|" not in text
