"""Sequential calibration (``analysis.study.calibrate``) on analytic responses: accuracy in ≤ 12 runs,
resume, the consistent set, the design-table layout, the driver adapter and bad input.

The analytic responses and their noise are in ``analysis/stats/analytic_response.py``; every run's noise is drawn from
its seed, so each number below is reproducible. Reference fractions come from
``benchmarks/bench_calibrate.py`` (results/calibration_benchmark/fake_benchmark.md).
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import optimize

from analysis.stats import analytic_response
from analysis.study import calibrate, driver
from analysis.cli import main
from analysis.tables import read_factors

FACTORS = read_factors()
TARGET = 28.14


def settings(**kw) -> calibrate.Settings:
    return calibrate.make_settings(FACTORS, kw.pop("target", TARGET), backend="analytic", **kw)


def run(tmp: Path, s: calibrate.Settings, simulator=None) -> dict:
    return calibrate.run_calibration(s, simulator or calibrate.analytic_simulator(s.fake), tmp, FACTORS)


def true_angle(point: dict[str, float], fake: str = "paper") -> float:
    params = {row["name"]: [point.get(sym, row["centre"])] for sym, row in FACTORS.iterrows()}
    return float(calibrate.analytic_responses()[fake].true_angle(pd.DataFrame(params))[0])


FAKE_REPOSE = f"{sys.executable} {Path(__file__).parent / 'fake_repose.py'}"


@pytest.fixture
def stand_in(monkeypatch):
    """The command line always runs the study driver: here with its test stand-in for YADE
    (``tests/fake_repose.py``, angle 30 + 5 x_E + 4 x_G - 2.5 x_D + x_E x_G on Table 2's coding)."""
    monkeypatch.setenv(driver.COMMAND_ENV, FAKE_REPOSE)


def run_cli(capsys, *args: str) -> tuple[int, str, str]:
    try:
        code = main(["calibrate", *args])
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def perfect_pass_rate(noise_sd: float, n_verify: int = 3, tolerance_pct: float = 1.0) -> float:
    """P(the mean of ``n_verify`` runs at a point whose true angle is the target lies within
    ``tolerance_pct`` of it) = P(|Z| <= z) = erf(z/√2), z = 1 % of 28.14 / (noise_sd/√n)."""
    z = tolerance_pct / 100 * TARGET / (noise_sd / np.sqrt(n_verify))
    return math.erf(z / math.sqrt(2))


@pytest.mark.parametrize("noise_sd, n_seeds", [
    # the `paper` response (Eq. 5) with its own noise sd 0.5 deg (a perfect point passes 67 %)
    (0.5, 20),
    # the seed-to-seed sd of the paper's own three verification runs (28.55, 28.05, 28.37 deg:
    # sd 0.25 deg), given to the calibration as --noise-sd (a perfect point passes 95 %)
    (0.25, 16),
])
def test_reaches_target_within_budget_on_most_seeds(tmp_path, noise_sd, n_seeds):
    """Thresholds from the requirement, not from measured rates (measured: 12/20 and 13/16 reached,
    14/20 and 14/16 within 1 % in truth; results/calibration_benchmark/fake_benchmark.md has 100 seeds).

    - "Most seeds": the noise-free angle at the chosen point lies within 1 % of the target
      in more than half of the seeds.
    - The 1 % rule on the mean of 3 verification runs cannot pass more often than at a perfect
      point (``perfect_pass_rate``, from the normal CDF), give or take 3 binomial sd of n seeds;
      a higher rate means the verification is not noisy as it should be. It must pass at least
      half as often as at a perfect point: below that the calibration's own error, not the
      verification noise, decides.
    - Each seed's verification mean is that of runs at the chosen point: within 4 sd of the mean
      of 3 runs (σ/√3) of the noise-free angle there (36 seeds: a false alarm has p ≈ 0.002).
    """
    fake = calibrate.analytic_responses()["paper"]
    perfect = perfect_pass_rate(noise_sd)
    assert perfect == pytest.approx({0.5: 0.670, 0.25: 0.949}[noise_sd], abs=0.001)
    reached, true_ok = [], []
    for seed in range(n_seeds):
        r = run(tmp_path / str(seed), settings(seed=seed, noise_sd=noise_sd),
                lambda rows: analytic_response.simulate(fake, rows, noise_sd))
        assert r["n_simulations"] <= 12
        assert r["n_verify"] == 3 and len(r["verification"]["angles_deg"]) == 3
        point = {s: r["chosen"][s] for s in r["factors"]}
        truth = true_angle(point)
        reached.append(r["reached"])
        true_ok.append(abs(truth - TARGET) / TARGET <= 0.01)
        mean = float(np.mean(r["verification"]["angles_deg"]))
        assert abs(mean - truth) <= 4 * noise_sd / np.sqrt(3), (seed, mean, truth)
        assert r["reached"] == (100 * abs(mean - TARGET) / TARGET <= 1.0)
    summary = f"reached {sum(reached)}/{n_seeds}, true angle within 1 % {sum(true_ok)}/{n_seeds}"
    assert np.mean(true_ok) > 0.5, summary
    binomial_sd = np.sqrt(perfect * (1 - perfect) / n_seeds)
    assert perfect / 2 <= np.mean(reached) <= perfect + 3 * binomial_sd, summary


def test_resume_after_interruption_repeats_no_run(tmp_path):
    calls: list[str] = []
    fake = calibrate.analytic_simulator("paper")

    class Killed(Exception):
        pass

    def counting(rows: pd.DataFrame) -> pd.DataFrame:
        calls.extend(rows["run_id"])
        return fake(rows)

    def killed_at_third_batch(rows: pd.DataFrame) -> pd.DataFrame:
        if len(set(calls)) >= 7:  # initial design (6) and one sequential run done
            raise Killed
        return counting(rows)

    s = settings(seed=4)
    with pytest.raises(Killed):
        run(tmp_path / "cal", s, killed_at_third_batch)
    assert (tmp_path / "cal" / "batch_03.csv").is_file()  # written before it was (to be) run
    assert len(pd.read_csv(tmp_path / "cal" / "responses.csv")) == 7
    resumed = run(tmp_path / "cal", s, counting)
    assert sorted(calls) == sorted(set(calls)) and len(calls) == resumed["n_simulations"] == 12
    straight = run(tmp_path / "straight", s)
    assert resumed["chosen"] == straight["chosen"]
    assert resumed["verification"]["angles_deg"] == straight["verification"]["angles_deg"]
    # a finished calibration rerun only reports
    calls.clear()
    again = run(tmp_path / "cal", s, counting)
    assert calls == [] and again["chosen"] == straight["chosen"]


def _true_surface(n: int) -> np.ndarray:
    """Points of the `paper` fake's surface theta = 28.14 inside the BBD region, coded: solved for F on an E, G grid."""
    (elo, ehi), (flo, fhi), (glo, ghi) = (calibrate.PAPER_BBD_REGION[s] for s in "EFG")
    pts = []
    for e in np.linspace(elo, ehi, n):
        for g in np.linspace(glo, ghi, n):
            h = lambda f: true_angle({"E": e, "F": f, "G": g}) - TARGET  # noqa: E731
            if h(flo) < 0 < h(fhi):
                f = optimize.brentq(h, flo, fhi)
                pts.append([(e - 0.30) / 0.10, (f - 0.38) / 0.07, (g - 0.07) / 0.03])
    return np.array(pts)


def test_consistent_set_contains_the_true_solution_surface(tmp_path):
    surface = _true_surface(15)
    assert len(surface) > 30
    for seed in range(5):
        s = settings(seed=seed)
        r = run(tmp_path / str(seed), s)
        runs = pd.read_csv(tmp_path / str(seed) / "responses.csv")
        gp = calibrate.fit_surrogate(s, runs, FACTORS)
        mask, *_ = calibrate.consistent_mask(gp, surface, TARGET, s.target_sd, s.level)
        # The criterion is a 95 % one, |mu - target| <= 1.96 sqrt(s^2 + target_sd^2), so a calibrated
        # surrogate keeps at least 95 % of the true surface's points; 0.9 allows for the points being
        # one correlated surface, not independent draws (measured: 100 % in each of these seeds).
        assert mask.mean() >= 0.9, (seed, mask.mean())
        # the reported extent holds the true surface's consistent points, and the sample is consistent
        sample = pd.read_csv(tmp_path / str(seed) / "consistent_set.csv")
        assert len(sample) == len(r["consistent_set"]["sample"]) > 0
        assert (sample["implausibility"] <= 1.96).all()
        for j, sym in enumerate("EFG"):
            lo, hi = r["consistent_set"]["extent"][sym]
            actual = s.centre[j] + s.half_range[j] * surface[mask, j]
            tol = 0.1 * s.half_range[j]  # the extent is read off 4096 quasi-random points: 16 per axis
            assert lo - tol <= actual.min() and actual.max() <= hi + tol
    # far from the surface nothing is consistent: the region's corners give 21.99 and 35.74 deg
    corners = np.array([[-1.0, -1.0, -1.0], [1.0, 1.0, 1.0]])
    mask, *_ = calibrate.consistent_mask(gp, corners, TARGET, s.target_sd, s.level)
    assert not mask.any()


def test_design_tables_follow_the_designs_layout(tmp_path):
    r = run(tmp_path / "cal", settings(seed=1, fixed={"H": 0.15}))
    runs = pd.read_csv(tmp_path / "cal" / "responses.csv")
    batch1 = pd.read_csv(tmp_path / "cal" / "batch_01.csv")
    names = list(FACTORS["name"])
    assert list(batch1.columns) == (["run_id", *FACTORS.index, *names, "batch", "phase", "predicted_deg",
                                     "predicted_sd_deg", "replicate", "seed"])
    assert runs["run_id"].tolist() == [f"cal_{i:02d}" for i in range(1, 13)]
    assert runs["seed"].is_unique
    # calibrated factors coded on the region, the others on Table 2; H fixed by the user
    assert np.allclose(runs["E"], (runs["mu_s_qq"] - 0.30) / 0.10)
    assert (runs["mu_r_qp"] == 0.15).all() and np.allclose(runs["H"], (0.15 - 0.11) / 0.08)
    assert (runs["mu_s_qp"].between(0.31, 0.45)).all() and (runs["A"] == 0).all()
    ver = runs[runs["phase"] == "verify"]
    assert ver["replicate"].tolist() == [1, 2, 3] and ver["mu_s_qq"].nunique() == 1
    assert r["chosen"]["params"]["mu_r_qp"] == 0.15
    assert [h["phase"] for h in r["history"]] == ["initial", "sequential", "sequential", "sequential", "verify"]


def test_cli_json_contract(tmp_path, capsys, stand_in):
    # Table 2's region: the stand-in's 28.14 deg lies inside it, not inside the BBD one.
    code, out, err = run_cli(capsys, "--target", "28.14", "--out", str(tmp_path / "c"), "--region", "table2",
                             "--seed", "2", "--json")
    assert code == 0, err
    r = json.loads(out)
    for key in ("chosen", "predicted_deg", "interval_mean_deg", "interval_new_run_deg", "n_simulations",
                "verification", "reached", "rule", "consistent_set", "history", "settings"):
        assert key in r, key
    # the chosen point: inside Table 2's region, the other factors at Table 2's middle
    # (paper, Results: 0.25, 0.36, 0.38, 0.50, 0.11), echoed in the parameters that were run
    ch = r["chosen"]
    for sym, name in (("E", "mu_s_qq"), ("F", "mu_s_qp"), ("G", "mu_r_qq")):
        lo, hi = FACTORS.at[sym, "low"], FACTORS.at[sym, "high"]
        assert lo <= ch[sym] <= hi and ch["params"][name] == ch[sym], sym
        e_lo, e_hi = r["consistent_set"]["extent"][sym]
        assert lo <= e_lo <= e_hi <= hi, sym
    assert {k: ch["params"][k] for k in ("poisson_quinoa", "poisson_pla", "restitution_qq", "restitution_qp",
                                         "mu_r_qp")} == pytest.approx({"poisson_quinoa": 0.25, "poisson_pla": 0.36,
                                                                      "restitution_qq": 0.38, "restitution_qp": 0.5,
                                                                      "mu_r_qp": 0.11})
    # intervals: the mean's inside the new run's, both around the prediction
    lo, hi = r["interval_mean_deg"]
    nlo, nhi = r["interval_new_run_deg"]
    assert nlo < lo < r["predicted_deg"] < hi < nhi
    # the verification by hand: relative error of each run and of the mean, and the t-test with
    # 2 df, p = 1 − |t|/√(2 + t²) (closed form of Student's t with 2 df)
    v = r["verification"]
    a = np.array(v["angles_deg"])
    assert len(a) == r["n_verify"] == 3
    assert v["relative_errors_pct"] == pytest.approx(list(100 * np.abs(a - TARGET) / TARGET))
    assert v["mean_relative_error_pct"] == pytest.approx(np.mean(100 * np.abs(a - TARGET) / TARGET))
    assert v["relative_error_of_mean_pct"] == pytest.approx(100 * abs(a.mean() - TARGET) / TARGET)
    t = (a.mean() - TARGET) / (a.std(ddof=1) / np.sqrt(3))
    assert v["t"] == pytest.approx(t) and v["t_test_p"] == pytest.approx(1 - abs(t) / np.sqrt(2 + t * t))
    assert r["reached"] == (v["relative_error_of_mean_pct"] <= 1.0)
    code, out, err = run_cli(capsys, "--target", "28.14", "--out", str(tmp_path / "c"), "--region", "table2",
                             "--seed", "2")
    assert code == 0 and "reached:" in out and "consistent set" in out


def test_driver_backend_runs_through_the_study_driver_and_resumes(tmp_path, monkeypatch):
    # The real driver (`python -m analysis run`) with its test stand-in for YADE,
    # tests/fake_repose.py (angle = 30 + 5 x_E + 4 x_G - 2.5 x_D + x_E x_G, coded on
    # Table 2, noise sd 0.2 deg): 28.14 deg lies inside Table 2's region, not the BBD one.
    # E and G only, 4 initial + 1 sequential + 2 verification runs, to keep it short.
    events = tmp_path / "events.log"
    monkeypatch.setenv(driver.COMMAND_ENV, FAKE_REPOSE)
    monkeypatch.setenv("FAKE_REPOSE_LOG", str(events))
    s = calibrate.make_settings(FACTORS, TARGET, ["E", "G"], region="table2", budget=7, n_verify=2, noise_sd=0.2,
                                seed=3, backend="driver", profile="tiny")
    out = tmp_path / "cal"
    real = calibrate.make_simulator(s, out)

    def killed_after_driver(rows: pd.DataFrame) -> pd.DataFrame:
        got = real(rows)
        if "cal_05" in set(rows["run_id"]):
            raise KeyboardInterrupt  # the driver finished cal_05, the calibration died before recording it
        return got

    with pytest.raises(KeyboardInterrupt):
        calibrate.run_calibration(s, killed_after_driver, out, FACTORS)
    r = calibrate.run_calibration(s, real, out, FACTORS)
    started = [line.split()[0] for line in events.read_text().splitlines() if line.split()[1] == "start"]
    assert sorted(started) == [f"cal_{i:02d}" for i in range(1, 8)]  # each run once, cal_05 not rerun
    assert r["n_simulations"] == 7 and r["reached"], r["verification"]
    echoed = json.loads((out / "runs" / "cal_07" / "result.json").read_text())["params"]
    assert echoed["mu_s_qq"] == r["chosen"]["params"]["mu_s_qq"]


@pytest.mark.parametrize("args, message", [
    (["--target", "60"], "out of reach of the region"),
    (["--target", "12"], "out of reach of the region"),
    (["--target", "95"], "not a repose angle"),
    (["--target", "28.14", "--factors", "E,X"], "X not in the factors table"),
    (["--target", "28.14", "--budget", "8"], "--budget: 8 is too small"),
    (["--target", "28.14", "--initial", "3"], "--initial: 3 runs cannot fit"),
    (["--target", "28.14", "--verify-runs", "1"], "at least 2 repeats"),
    (["--target", "28.14", "--region", "E=0.4:0.2"], "low 0.4 must be below high 0.2"),
    (["--target", "28.14", "--region", "A=0.2:0.3"], "A is not calibrated"),
    (["--target", "28.14", "--region", "E=0.2"], "not SYMBOL=LOW:HIGH"),
    (["--target", "28.14", "--fixed", "E=0.3"], "E is calibrated"),
    (["--target", "28.14", "--profile", "nonesuch"], "--profile: 'nonesuch' is unknown"),
])
def test_bad_input_is_one_clear_line(tmp_path, capsys, stand_in, args, message):
    code, out, err = run_cli(capsys, *args, "--out", str(tmp_path / "c"))
    assert code == 2
    ran = "out of reach" in message  # the driver's summary of each batch comes first, on stderr
    error = err.splitlines()[-1] if ran else err
    assert error.startswith("error: ") and message in error and error.count("\n") == (0 if ran else 1), err


def test_resume_with_other_settings_or_foreign_folder_is_refused(tmp_path, capsys, stand_in):
    out = tmp_path / "c"
    assert run_cli(capsys, "--target", "28.14", "--out", str(out), "--region", "table2", "--budget", "10")[0] == 0
    code, _, err = run_cli(capsys, "--target", "28.14", "--out", str(out), "--region", "table2")
    assert code == 2 and "other settings (budget: 10 -> 12)" in err
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("x")
    code, _, err = run_cli(capsys, "--target", "28.14", "--out", str(tmp_path / "other"))
    assert code == 2 and "not a calibration folder" in err
