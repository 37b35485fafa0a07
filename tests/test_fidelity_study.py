"""The fidelity studies' paired comparison and sequential sampling (``analysis.study.fidelity``).

Hand-computed intervals, a planted paired difference that must be found, and the
sequential rule ("seed pairs added until each paired difference's 95 %
interval has a half-width of at most 1 deg") run through the real driver with the
test stand-in for the simulator (``tests/fake_repose.py``: its angle does not depend on
the modulus, so `fast` and `paper` runs of one seed agree exactly).
"""
from __future__ import annotations

import sys
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis.study import driver, fidelity

FAKE = Path(__file__).with_name("fake_repose.py")


def runs_table(diff: np.ndarray, base: np.ndarray, point: str = "low") -> pd.DataFrame:
    """``collect``-shaped rows of the profile study: `paper` at ``base``, `fast` at ``base + diff``."""
    rows = []
    for i, (b, d) in enumerate(zip(base, diff), start=1):
        for group, angle, top5 in (("paper", b, b - 1.0), ("fast", b + d, b - 1.0 + d / 2)):
            rows.append({"study": "profile", "group": group, "point": point, "run_id": f"{point}_s{i}",
                         "status": "ok", "angle_height_deg": angle, "angle_top5_deg": top5,
                         "angle_profile_deg": angle - 5.0, "wall_time_s": 100.0})
    return pd.DataFrame(rows)


def test_planted_paired_difference_found_with_hand_computed_interval() -> None:
    rng = np.random.default_rng(7)
    diff = 2.0 + rng.normal(0.0, 0.8, 12)     # planted: fast reads 2 deg above paper
    base = 30.0 + rng.normal(0.0, 1.5, 12)    # seed-to-seed spread shared by the pair
    t = fidelity.compare(runs_table(diff, base))
    fast = t[t["group"] == "fast"].iloc[0]
    # by hand: mean of the pair differences, t(0.975, n - 1) s / sqrt(n)
    assert fast["diff_deg"] == pytest.approx(diff.mean(), abs=1e-12)
    half = stats.t.ppf(0.975, 11) * diff.std(ddof=1) / np.sqrt(12)
    assert fast["diff_ci95_deg"] == pytest.approx(half, rel=1e-12)
    assert fast["diff_deg"] - fast["diff_ci95_deg"] > 0.0  # the planted effect is found
    # the other readings are paired alike: top-5 planted at half the apex's difference
    assert fast["diff_top5_deg"] == pytest.approx(diff.mean() / 2, abs=1e-12)
    assert fast["diff_top5_ci95_deg"] == pytest.approx(half / 2, rel=1e-12)
    assert fast["diff_profile_deg"] == pytest.approx(diff.mean(), abs=1e-12)
    ref = t[t["group"] == "paper"].iloc[0]
    assert ref["diff_deg"] == 0.0 and ref["diff_ci95_deg"] == 0.0
    # pairs count only seeds finished in both groups
    runs = runs_table(diff, base)
    runs = runs[~((runs["group"] == "paper") & runs["run_id"].isin(["low_s1", "low_s2"]))]
    assert fidelity.compare(runs).set_index("group").loc["fast", "pairs"] == 10


def test_null_difference_interval_contains_zero() -> None:
    rng = np.random.default_rng(11)
    t = fidelity.compare(runs_table(rng.normal(0.0, 0.8, 15), 30.0 + rng.normal(0.0, 1.5, 15)))
    fast = t[t["group"] == "fast"].iloc[0]
    assert abs(fast["diff_deg"]) < fast["diff_ci95_deg"]


def test_enough_needs_every_point_within_the_target() -> None:
    def table(ci_low: float, ci_high: float | None) -> pd.DataFrame:
        rows = [{"study": "profile", "point": "low", "group": "fast", "diff_ci95_deg": ci_low},
                {"study": "profile", "point": "low", "group": "paper", "diff_ci95_deg": 0.0}]
        if ci_high is not None:
            rows.append({"study": "profile", "point": "high", "group": "fast", "diff_ci95_deg": ci_high})
        return pd.DataFrame(rows)

    assert fidelity.enough(table(0.7, 0.99), "profile", 1.0)
    assert not fidelity.enough(table(0.7, 1.01), "profile", 1.0)
    assert not fidelity.enough(table(0.7, None), "profile", 1.0)           # a point without pairs
    assert not fidelity.enough(table(float("nan"), 0.5), "profile", 1.0)   # one pair: no interval
    assert not fidelity.enough(table(0.5, 0.5).iloc[0:0], "profile", 1.0)  # nothing finished


@pytest.fixture
def fake_sim(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(driver.COMMAND_ENV, f"{sys.executable} {FAKE}")


def finished(folder: Path) -> set[str]:
    return {p.parent.name for p in folder.glob("*/result.json")}


def test_sequential_study_stops_at_the_first_look_when_the_pairs_agree(tmp_path: Path, fake_sim) -> None:
    n = fidelity.run_study("profile", tmp_path, workers=2, seeds=6, target_ci=1.0, min_seeds=2)
    assert n == 2
    for group in ("fast", "mid", "paper"):
        assert finished(tmp_path / "profile" / group) == {"low_s1", "high_s1", "low_s2", "high_s2"}


def test_sequential_study_adds_pairs_until_its_cap(tmp_path: Path, fake_sim,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    looks = []
    monkeypatch.setattr(fidelity, "enough", lambda table, study, target: looks.append(len(table)) or False)
    n = fidelity.run_study("profile", tmp_path, workers=2, seeds=5, target_ci=1.0, min_seeds=2)
    assert n == 5
    assert len(looks) == 2  # at 2 and 4 seeds; at the cap (5) it stops without a look
    want = {f"{p}_s{i}" for p in ("low", "high") for i in range(1, 6)}
    for group in ("fast", "mid", "paper"):
        assert finished(tmp_path / "profile" / group) == want
        assert len(pd.read_csv(tmp_path / "profile" / group / "design.csv")) == 10


def test_a_group_run_further_keeps_its_design(tmp_path: Path, fake_sim) -> None:
    """A group already holding more seeds than a look needs is neither rerun nor cut back."""
    fidelity.run_study("profile", tmp_path, workers=2, seeds=3)
    before = {g: (tmp_path / "profile" / g / "responses.csv").read_text() for g in ("fast", "paper")}
    assert fidelity.run_study("profile", tmp_path, workers=2, seeds=6, target_ci=1.0, min_seeds=2) == 2
    for g, text in before.items():
        assert (tmp_path / "profile" / g / "responses.csv").read_text() == text
        assert len(pd.read_csv(tmp_path / "profile" / g / "design.csv")) == 6


def test_a_group_held_by_another_driver_is_a_clear_error(tmp_path: Path) -> None:
    """Two runners on one comparison: the second stops with one line naming the folder, status 2."""
    import subprocess

    folder = tmp_path / "profile" / "fast"
    folder.mkdir(parents=True)
    with driver._DirLock(folder):  # the lock a running driver holds on its folder
        cp = subprocess.run([sys.executable, str(Path(__file__).parents[1] / "benchmarks" / "fidelity.py"),
                             "--study", "profile", "--out", str(tmp_path), "--seeds", "2"],
                            capture_output=True, text=True, timeout=300)
    assert cp.returncode == 2, cp.stderr
    assert "Traceback" not in cp.stderr and "being run by another driver" in cp.stderr, cp.stderr
    assert str(folder) in cp.stderr


@pytest.mark.parametrize("n", [1, 10, 11, 12, 25])
def test_a_smaller_design_runs_the_same_runs(n: int) -> None:
    """Sequential sampling grows the design look by look: a run_id must keep its parameters,
    or a finished run would be superseded when the design grows."""
    big, small = fidelity.point_table(("low", "high"), 25), fidelity.point_table(("low", "high"), n)
    assert len(small) == 2 * n and small["run_id"].is_unique
    same = big.set_index("run_id").loc[small["run_id"]].reset_index()
    pd.testing.assert_frame_equal(same, small, check_like=True)


def test_two_workers_start_runs_of_one_point_side_by_side() -> None:
    """The high point's runs take ~1.7 times the low point's: each pair of rows that two
    workers start together must be of one point, else a core idles at the end of each look."""
    t = fidelity.point_table(("low", "high"), 14)
    point = t["run_id"].str.split("_").str[0]
    assert (point.iloc[0::2].to_numpy() == point.iloc[1::2].to_numpy()).all()
    assert list(t["run_id"].head(6)) == ["low_s1", "low_s2", "high_s1", "high_s2", "low_s3", "low_s4"]


def decision_table(rows: list[tuple[str, str, float, float, float]], pairs: int = 24) -> pd.DataFrame:
    """``compare``-shaped rows (group, point, diff, ci95, wall) of the profile study with ``pairs``
    seed pairs each, `paper` added."""
    out = [{"study": "profile", "group": g, "point": p, "diff_deg": d, "diff_ci95_deg": ci, "wall_median_s": w,
            "pairs": pairs} for g, p, d, ci, w in rows]
    out += [{"study": "profile", "group": "paper", "point": p, "diff_deg": 0.0, "diff_ci95_deg": 0.0,
             "wall_median_s": 1500.0, "pairs": 0} for p in ("low", "high")]
    return pd.DataFrame(out)


def test_choose_profile_takes_fast_when_it_is_within_a_degree() -> None:
    c = fidelity.choose_profile(decision_table([("fast", "low", 0.4, 0.6, 90.0), ("fast", "high", -0.9, 0.7, 140.0)]))
    assert (c["profile"], c["within"], c["complete"], c["narrow"]) == ("fast", True, True, True)
    assert c["differences"]["fast"]["high"] == [-0.9, 0.7]


def test_choose_profile_takes_the_cheapest_passing_profile() -> None:
    rows = [("fast", "low", 0.2, 0.6, 90.0), ("fast", "high", 1.5, 0.6, 140.0),   # fails at high
            ("mid", "low", 0.1, 0.8, 300.0), ("mid", "high", 0.6, 0.9, 450.0),
            ("stiff", "low", 0.0, 0.5, 700.0), ("stiff", "high", 0.2, 0.5, 900.0)]
    c = fidelity.choose_profile(decision_table(rows))
    assert (c["profile"], c["within"], c["complete"]) == ("mid", True, True)


def test_choose_profile_falls_back_to_fast_with_its_bias_and_flags_wide_intervals() -> None:
    failing = decision_table([("fast", "low", -1.2, 0.6, 90.0), ("fast", "high", 0.3, 0.6, 140.0)])
    assert (fidelity.choose_profile(failing)["profile"], fidelity.choose_profile(failing)["within"]) == ("fast", False)
    assert "its bias must be stated" in fidelity.decision_text(failing)
    wide = decision_table([("fast", "low", 0.2, 1.4, 90.0), ("fast", "high", 0.3, 0.6, 140.0)])
    c = fidelity.choose_profile(wide)
    assert (c["profile"], c["within"], c["complete"], c["narrow"]) == ("fast", True, True, False)
    assert "An interval is wider than ±1°" in fidelity.decision_text(wide)
    one_point = decision_table([("fast", "low", 0.2, 0.5, 90.0)])
    assert fidelity.choose_profile(one_point)["within"] is False  # a point without pairs passes nothing
    assert fidelity.choose_profile(one_point)["complete"] is False


def test_choose_profile_decides_only_with_24_pairs_everywhere_however_narrow() -> None:
    """Issue 32 asks for at least 24 pairs a point, as on the old model: narrow intervals from
    fewer pairs do not end the comparison, and one short group at one point keeps it open."""
    rows = [("fast", "low", -2.4, 0.3, 90.0), ("fast", "high", -0.5, 0.3, 140.0),
            ("mid", "low", -0.6, 0.3, 300.0), ("mid", "high", 0.4, 0.3, 450.0)]
    assert fidelity.choose_profile(decision_table(rows, pairs=23))["complete"] is False
    table = decision_table(rows)
    assert fidelity.choose_profile(table)["complete"] is True
    table.loc[(table["group"] == "fast") & (table["point"] == "high"), "pairs"] = 23
    c = fidelity.choose_profile(table)
    assert (c["profile"], c["within"], c["complete"]) == ("mid", True, False)
    assert "**Not decisive yet**: a group has fewer than 24 seed pairs" in fidelity.decision_text(table)
    assert fidelity.choose_profile(decision_table(rows), min_pairs=25)["complete"] is False


def test_default_profile_follows_the_committed_comparison() -> None:
    """``params.DEFAULT_PROFILE`` is the rule's choice once results/profile_check is decisive; `paper` until then."""
    from analysis import contract
    from analysis.paths import RESULTS

    path = RESULTS / "profile_check" / "fidelity.csv"
    if not path.is_file():
        pytest.skip("results/profile_check/fidelity.csv not committed")
    c = fidelity.choose_profile(pd.read_csv(path))
    assert contract.DEFAULT_PROFILE == (c["profile"] if c["complete"] else "paper"), c


def test_calibrated_point_runs_the_default_profile_and_lists_each_run(tmp_path: Path, fake_sim) -> None:
    """Two seeds under the default profile; the old model's kept runs are never run, but listed and paired."""
    from analysis import contract

    kept = tmp_path / "calibrated" / "old_model"
    fidelity.run_study("calibrated", tmp_path, workers=2)
    assert not kept.exists()  # a kept group is only read
    rows = pd.read_csv(tmp_path / "calibrated" / "default" / "responses.csv")
    assert len(rows) == 2 and set(rows["profile"]) == {contract.DEFAULT_PROFILE}
    design = pd.read_csv(tmp_path / "calibrated" / "default" / "design.csv")
    assert design[["mu_s_qq", "mu_s_qp", "mu_r_qq"]].drop_duplicates().values.tolist() == [[0.26, 0.38, 0.08]]
    # The old model's runs: the same seeds, 1.5 and 2.5 deg steeper.
    kept.mkdir()
    old = rows.assign(angle_height_deg=rows["angle_height_deg"] + [1.5, 2.5])
    old.to_csv(kept / "responses.csv", index=False)
    text = fidelity.write_tables(tmp_path)
    table = text.split("Each run:")[1]
    for rid, group in (("paper_s1", "default"), ("paper_s2", "default"), ("paper_s1", "old_model")):
        assert f"| {rid} | {group} |" in table
    for group, runs in (("default", rows), ("old_model", old)):  # each model's spread, not pooled
        apex = runs["angle_height_deg"]
        assert f"- {group}, apex angle [deg]: mean {apex.mean():.2f}, sd {apex.std(ddof=1):.2f}" in table
    new = text.split("Each run:")[0]
    assert "| paper | default |  | 2 | 2 |" in new and "| -2.00 | 6.35 |" in new  # t(0.975, 1) * 0.5 / sqrt 2
    assert "| paper | old_model | yes | 2 | 2 |" in new


def test_pass_share_is_the_pla_pass_cpu_over_the_run_cpu_per_group() -> None:
    """Hand-computed shares: 10/40, 30/100, 20/100 -> median 0.25; a run without the pass left out."""
    t = runs_table(np.zeros(4), np.full(4, 30.0))
    t["cpu_time_s"] = [40.0, 40.0, 100.0, 100.0, 100.0, 100.0, 50.0, 50.0]
    t["rolling_fix_cpu_s"] = [10.0, 4.0, 30.0, 10.0, 20.0, 10.0, np.nan, np.nan]  # seed 4 ran before the pass was timed
    share = fidelity.pass_share(t, "profile").set_index("group")
    assert share.loc["paper", "n"] == 3 and share.loc["fast", "n"] == 3
    assert share.loc["paper", ["median", "min", "max"]].tolist() == pytest.approx([0.25, 0.20, 0.30])
    assert share.loc["fast", ["median", "min", "max"]].tolist() == pytest.approx([0.10, 0.10, 0.10])
    assert fidelity.pass_share(t.drop(columns="rolling_fix_cpu_s"), "profile").empty
    assert fidelity.pass_share(t, "modulus").empty  # no run of that study


def test_cost_ratio_pairs_each_run_with_its_reference_seed() -> None:
    """Hand-computed: `fast` wall 50, 30, 80 s over `paper`'s 100 s -> median 0.5, range 0.3-0.8;
    steps 10, 20, 30 over 20 -> 0.5, 1.0, 1.5; a seed whose `paper` run failed is no pair."""
    t = runs_table(np.zeros(4), np.full(4, 30.0))
    fast, paper = t["group"] == "fast", t["group"] == "paper"
    t.loc[fast, "wall_time_s"] = [50.0, 30.0, 80.0, 1.0]
    t.loc[paper, "wall_time_s"] = 100.0
    t["steps"] = np.where(fast, 0.0, 20.0)
    t.loc[fast, "steps"] = [10.0, 20.0, 30.0, 1.0]
    t.loc[paper & (t["run_id"] == "low_s4"), "status"] = "failed"
    r = fidelity.cost_ratio(t, "profile").set_index("group").loc["fast"]
    assert r["pairs"] == 3
    assert [r["wall_time_s_median"], r["wall_time_s_min"], r["wall_time_s_max"]] == pytest.approx([0.5, 0.3, 0.8])
    assert [r["steps_median"], r["steps_min"], r["steps_max"]] == pytest.approx([1.0, 0.5, 1.5])
    assert "cpu_time_s_median" not in r  # not logged: not shown
    line = fidelity._cost_lines(fidelity.cost_ratio(t, "profile"), "paper")[0]
    assert "fast at the low point, 3 pairs: wall 0.50 (0.30–0.80), steps 1.00 (0.50–1.50)" in line
    assert fidelity.cost_ratio(t, "modulus").empty


def test_run_rows_show_the_effective_profile_and_fall_back_for_old_runs() -> None:
    """A `fast` run with `mid`'s moduli (the profile check's runs) records profile `fast`; the table shows `mid`."""
    t = pd.DataFrame({"study": "profile", "status": "ok", "run_id": ["a", "b", "c"],
                      "profile": ["fast", "fast", "fast"], "profile_effective": ["mid", np.nan, "fast"]})
    assert fidelity.run_rows(t, "profile")["profile"].tolist() == ["mid", "fast", "fast"]
    assert fidelity.run_rows(t.drop(columns="profile_effective"), "profile")["profile"].tolist() == ["fast"] * 3


# repose.py's lines (main, Repose.resume/restore): a first attempt resumed once and lost its
# checkpoint, a second one resumed from the compact state after a refused and a failed resume.
LOG_OF_TWO_ATTEMPTS = """\
[09:49:19] new run: profile mid, 7000 grains, dt = 3.928e-06 s (0.20 T_R), funnel 50-76.0 mm
[11:26:49] resumed from checkpoint.yade.gz at t = 0.9000 s, step 229104, 2686 grains generated
[12:00:01] no checkpoint: the earlier attempt's progress (last logged: t = 1.000 s) is lost; starting again from t = 0
[12:00:02] new run: profile mid, 7000 grains, dt = 4.910e-06 s (0.25 T_R), funnel 50-76.0 mm
[13:10:00] resume refused: fingerprint 0123456789abcdef recorded, fedcba9876543210 now
[13:11:00] resume failed: checkpoint.yade.gz: not a readable YADE checkpoint of this script (move it aside)
[13:12:00] resumed from the compact state state.npz at t = 0.2000 s, step 40728, 600 grains generated (590 alive, 90 contacts)
[14:00:00] stop: rest; angle (Eq. 1) 27.1 deg, profile 24.0 deg; 3770 grains on the chassis, 90 removed; 9000.0 s wall
"""


def test_segment_starts_follow_the_latest_attempt_of_a_log() -> None:
    from analysis import provenance

    assert provenance.segment_starts(LOG_OF_TWO_ATTEMPTS) == ["new", "compact state"]
    assert provenance.segment_starts(LOG_OF_TWO_ATTEMPTS.split("[12:00:01]")[0]) == ["new", "checkpoint"]
    assert provenance.segment_starts("[11:26:49] resumed from checkpoint.yade.gz at t = 0.9 s\n") == []


def test_segments_name_their_commits_and_what_changed_in_yade_scripts(tmp_path: Path) -> None:
    # Real commits of this repository: 839f62a..76bab6b left yade_scripts/ as it was (the two
    # finished full-size runs span them); dbe7fae..2b425e1 is the quinoa-quinoa rolling fix.
    from analysis import provenance

    full = {c: provenance._RUNFILES._git(provenance.ROOT, "rev-parse", c) for c in
            ("839f62a", "76bab6b", "dbe7fae", "2b425e1")}
    if any(v is None for v in full.values()):
        pytest.skip("this clone lacks the history (a shallow clone)")
    full = {k: v.strip() for k, v in full.items()}
    rows = []
    for rid, (a, b) in {"same_s1": ("839f62a", "76bab6b"), "fixed_s1": ("dbe7fae", "2b425e1"),
                        "one_s1": ("2b425e1", None)}.items():
        segs = [{"commit": full[a], "dirty": False}] + ([{"commit": full[b], "dirty": True}] if b else [])
        folder = tmp_path / "calibrated" / "default" / rid
        folder.mkdir(parents=True)
        (folder / "result.json").write_text(json.dumps({"provenance": {"segments": segs}}))
        rows.append({"study": "calibrated", "group": "default", "run_id": rid, "status": "ok"})
    # fixed_s1: its log and processors (an earlier attempt lost its checkpoint: its lines do not count)
    fixed = tmp_path / "calibrated" / "default" / "fixed_s1"
    (fixed / "yade.log").write_text(LOG_OF_TWO_ATTEMPTS, encoding="utf-8")
    res = json.loads((fixed / "result.json").read_text())
    for seg, cpu in zip(res["provenance"]["segments"], ("AMD EPYC", "Intel Xeon")):
        seg["machine"] = {"cpu": cpu, "cores": 2}
    (fixed / "result.json").write_text(json.dumps(res))
    lines = fidelity.segment_lines(tmp_path, pd.DataFrame(rows))
    text = "\n".join(lines)
    assert ("- same_s1 (default): 2 segments, 839f62a → 76bab6b*; yade_scripts/ the same at every commit; "
            "processor not recorded") in text
    assert "- fixed_s1 (default): 2 segments, dbe7fae → 2b425e1* (compact state); yade_scripts/ changed: " in text
    fixed_line = text.split("fixed_s1")[1].splitlines()[0]
    assert "yade_scripts/quinoa.py" in fixed_line and fixed_line.endswith("; processors AMD EPYC → Intel Xeon")
    assert "one_s1" not in text  # one segment: nothing to say
