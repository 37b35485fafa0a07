"""The study chain (``run_all.sh`` and ``python -m analysis stage ...``) on a fake simulator.

THE SIMULATOR IS REPLACED in these tests: ``tests/fake_repose.py`` (selected with the
driver's ``QUINOA_REPOSE_COMMAND``) returns a planted angle, 30 + 5 x_E + 4 x_G − 2.5 x_D
+ x_E x_G degrees plus N(0, 0.2²) noise (coded by ``doe_tables/factors.csv``). The test
knows the answer, the chain does not: it must keep D, E, G, walk D down and E, G up, and
land where the planted angle equals the target.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import optimize

from analysis.study import driver
from analysis.cli import main
from analysis.paths import PB_CSV, RUN_ALL
from analysis.tables import read_factors
from tests.fake_repose import planted_angle
from tests.mdtables import by, table_after

FAKE = Path(__file__).with_name("fake_repose.py")
TARGET = 28.14
MIDDLE = {row["name"]: row["centre"] for _, row in read_factors().iterrows()}


def fake_env(events: Path, **extra: str) -> dict[str, str]:
    """The environment that routes the driver to the fake and logs its invocations to ``events``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("FAKE_REPOSE_")}
    return {**env, driver.COMMAND_ENV: f"{sys.executable} {FAKE}", "FAKE_REPOSE_LOG": str(events), **extra}


def run_all(results: Path, events: Path, *args: str, **extra: str) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(RUN_ALL), "--results", str(results), "--profile", "tiny", *args],
                          capture_output=True, text=True, env=fake_env(events, **extra), timeout=600)


def lines(path: Path) -> list[str]:
    return path.read_text().splitlines() if path.exists() else []


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> dict:
    """The chain run in two parts (stop after pb, then the rest), then once more."""
    root = tmp_path_factory.mktemp("study")
    results, events = root / "results", root / "events.log"
    first = run_all(results, events, "--stop-after", "pb")
    after_pb = lines(events)
    report_after_pb = (results / "report.md").read_text() if first.returncode == 0 else ""
    second = run_all(results, events)
    after_all = lines(events)
    third = run_all(results, events)
    return {"results": results, "events": events, "runs": [first, second, third], "report_after_pb": report_after_pb,
            "after_pb": after_pb, "after_all": after_all}


def test_chain_runs_in_parts_and_restarts_without_repeating_runs(study):
    for p in study["runs"]:
        assert p.returncode == 0, p.stderr[-3000:]
    assert len(study["after_pb"]) == 13                     # stopped after the screening
    assert "## 2. Steepest ascent\n\nNot run yet: `./run_all.sh --results" in study["report_after_pb"]
    pb_runs = {ln.split()[0] for ln in study["after_pb"]}
    later = [ln.split()[0] for ln in study["after_all"][13:]]
    assert not pb_runs & set(later) and len(later) == 6 + 15 + 3  # the restart ran only the later stages
    assert lines(study["events"]) == study["after_all"]      # third run: everything done, nothing run
    assert "13 were done before, 0 run now" in study["runs"][2].stdout
    # The screening design is the committed doe_tables/pb.csv.
    assert (study["results"] / "pb" / "design.csv").read_text() == PB_CSV.read_text()


def test_chain_finds_the_planted_factors_and_walks_the_right_way(study):
    res = study["results"]
    sig = json.loads((res / "pb" / "decisions.json").read_text())["significant"]
    assert sig["value"] == ["D", "E", "G"] and sig["automatic"]
    steep = json.loads((res / "steepest" / "steepest.json").read_text())
    assert steep["start"]["D"] > steep["end"]["D"]            # D lowers the angle: walked down
    assert steep["start"]["E"] < steep["end"]["E"] and steep["start"]["G"] < steep["end"]["G"]
    path = pd.read_csv(res / "steepest" / "responses.csv")
    assert np.all(np.diff(path["angle_height_deg"]) > 0)      # the angle rises along the path
    assert path["angle_height_deg"].min() < TARGET < path["angle_height_deg"].max()
    true = [planted_angle({**MIDDLE, **row[list(MIDDLE)].to_dict()}) for _, row in path.iterrows()]
    assert steep["best_step"] == int(path["step"].iloc[int(np.argmin(np.abs(np.array(true) - TARGET)))])
    bbd = pd.read_csv(res / "bbd" / "design.csv")
    centre = bbd[(bbd[["D", "E", "G"]] == 0).all(axis=1)].iloc[0]
    best = path[path["step"] == steep["best_step"]].iloc[0]
    assert all(centre[n] == pytest.approx(best[n]) for n in ("restitution_qp", "mu_s_qq", "mu_r_qq"))


def test_chain_lands_on_the_planted_optimum(study):
    res = study["results"]
    opt = json.loads((res / "bbd" / "decisions.json").read_text())["optimum"]
    names = {"D": "restitution_qp", "E": "mu_s_qq", "G": "mu_r_qq"}
    point = {**MIDDLE, **{names[s]: v for s, v in opt["value"].items()}}
    assert planted_angle(point) == pytest.approx(TARGET, abs=0.25)
    # The planted surface's point closest to the BBD centre (the chain's rule), in its coded units.
    coding = json.loads((res / "bbd" / "rsm.json").read_text())["coding"]
    c = np.array([coding[s]["centre"] for s in "DEG"])
    h = np.array([coding[s]["half_range"] for s in "DEG"])

    def angle(z: np.ndarray) -> float:
        return planted_angle({**MIDDLE, **{names[s]: v for s, v in zip("DEG", c + h * z)}})

    true = optimize.minimize(lambda z: z @ z, np.zeros(3), method="SLSQP",
                             constraints=[{"type": "eq", "fun": lambda z: angle(z) - TARGET}]).x
    chosen = np.array([opt["coded"][s] for s in "DEG"])
    assert np.linalg.norm(chosen - true) < 0.1
    ver = json.loads((res / "verify" / "verify.json").read_text())
    assert ver["n"] == 3 and ver["mean"] == pytest.approx(TARGET, abs=0.5)
    seeds = pd.read_csv(res / "verify" / "responses.csv")["seed"]
    assert seeds.nunique() == 3


def test_report_has_every_table_figure_and_decision(study):
    res = study["results"]
    text = (res / "report.md").read_text()
    for fragment in ("FAKE per-run command", "analogue of Table 3", "analogue of Table 4", "analogue of Table 5",
                     "analogue of Table 6", "analogue of Table 7", "analogue of Table 8", "Equation, actual units",
                     "Run costs", "The screening kept D, E, G, the paper E, F, G", "t-test"):
        assert fragment in text, fragment
    decisions = by(table_after(text, "## Decisions"), "stage", "decision")
    assert {("pb", "significant"), ("steepest", "best step"), ("bbd", "optimum")} <= set(decisions)
    assert decisions["pb", "significant"]["value"] == "D, E, G" and decisions["steepest", "best step"]["value"] == "3"
    figures = sorted(p.relative_to(res).as_posix() for p in res.glob("*/figures/*.png"))
    assert len(figures) >= 8 and all(f"]({f})" in text for f in figures)


def sig4(cell: str, value: float) -> bool:
    """A cell printed to 4 significant digits (as the report does) holds ``value``."""
    x = float(cell.replace(",", ""))
    return value == 0 and x == 0 or abs(x - value) <= 0.5 * 10 ** (np.floor(np.log10(abs(value))) - 3) + 1e-12


# Source: the paper -- calibrated E, F, G (0.26, 0.38, 0.08) and the middle levels of the others
# (Results), the measured coefficients (inclined plane, rolling and drop tests; DESIGN.md's
# table), Table 4's effects and contributions.
PAPER_POINT = {"A": 0.25, "B": 0.36, "C": 0.38, "D": 0.5, "E": 0.26, "F": 0.38, "G": 0.08, "H": 0.11}
MEASURED = {"A": "–", "B": "–", "C": "0.347", "D": "0.455", "E": "0.468", "F": "0.545", "G": "0.141", "H": "0.124"}
TABLE4 = {"A": (-0.14, 0.01), "B": (0.48, 0.10), "C": (-1.62, 1.16), "D": (-1.80, 1.38), "E": (10.79, 49.14),
          "F": (3.62, 5.53), "G": (9.21, 35.82), "H": (2.19, 2.03)}


def test_report_calibrated_parameters_table_cells(study):
    """The calibrated-parameters table, cell by cell: this study's point (the BBD decision, the
    others at the factors table's middle), the paper's point and the measured values."""
    res = study["results"]
    rows = by(table_after((res / "report.md").read_text(), "Calibrated parameters beside the paper's"), "factor")
    factors = read_factors()
    assert list(rows) == list(factors.index) == list("ABCDEFGH")
    opt = json.loads((res / "bbd" / "decisions.json").read_text())["optimum"]["value"]
    assert sorted(opt) == ["D", "E", "G"]
    for sym, r in rows.items():
        assert r["parameter"] == factors.at[sym, "name"]
        if sym in opt:
            assert r["how"] == "calibrated" and sig4(r["this study"], opt[sym]), sym
        else:
            assert r["how"] == "middle level" and sig4(r["this study"], factors.at[sym, "centre"]), sym
        assert sig4(r["paper"], PAPER_POINT[sym]), sym
        assert r["paper how"] == ("calibrated" if sym in "EFG" else "middle level"), sym
        assert r["measured"] == MEASURED[sym], sym


def test_report_screening_tables_cells_by_hand(study):
    """Table 3's and Table 4's analogues against pb/responses.csv by hand: effect = mean(+) − mean(−)
    over the 12 factorial runs, SS = 12·effect²/4, contribution = SS / corrected total of all 13
    runs; the paper columns are Table 4's."""
    res = study["results"]
    text = (res / "report.md").read_text()
    resp = pd.read_csv(res / "pb" / "responses.csv")
    design = by(table_after(text, "analogue of Table 3"), "run_id")
    assert list(design) == resp["run_id"].tolist()
    for _, run in resp.iterrows():
        cells = design[run["run_id"]]
        assert all(int(cells[s]) == run[s] for s in "ABCDEFGHJKL"), run["run_id"]
        assert sig4(cells["angle Eq.1 [°]"], run["angle_height_deg"]) and cells["status"] == "ok"
    y, fac = resp["angle_height_deg"], resp[(resp[list("ABCDEFGH")] != 0).any(axis=1)]
    assert len(fac) == 12
    total = float(((y - y.mean()) ** 2).sum())
    effects = by(table_after(text, "analogue of Table 4"), "factor")
    assert list(effects)[:3] == ["E", "G", "D"]  # ranked: the planted 5, 4 and -2.5 deg (coded) come first
    for sym, r in effects.items():
        e = fac.loc[fac[sym] > 0, "angle_height_deg"].mean() - fac.loc[fac[sym] < 0, "angle_height_deg"].mean()
        ss = 12 * e**2 / 4
        assert sig4(r["effect [°]"], e) and sig4(r["sum of squares"], ss), sym
        assert sig4(r["contribution [%]"], 100 * ss / total), sym
        assert float(r["paper effect [°]"]) == TABLE4[sym][0] and float(r["paper contribution [%]"]) == TABLE4[sym][1]
        assert int(r["rank"]) == list(effects).index(sym) + 1
    # The planted angle 30 + 5 x_E + 4 x_G − 2.5 x_D + x_E x_G has effects 2·(5, 4, −2.5) deg. In a
    # 12-run PB design the E x G interaction (effect 2) is partially aliased, ±1/3, with every other
    # column (±0.67 deg on D), and the noise (sd 0.2 deg) gives an effect an sd of 0.2·2/√12 = 0.115:
    # allow 0.67 + 0.5 (over 4 sd).
    for sym, planted in (("E", 10.0), ("G", 8.0), ("D", -5.0)):
        assert abs(float(effects[sym]["effect [°]"]) - planted) < 2 / 3 + 0.5, sym


def test_report_steepest_verify_and_costs_tables_cells(study):
    res = study["results"]
    text = (res / "report.md").read_text()
    for marker, stage in (("analogue of Table 5", "steepest"), ("Verification runs at that point", "verify")):
        rows = table_after(text, marker)
        resp = pd.read_csv(res / stage / "responses.csv")
        assert [r["run_id"] for r in rows] == resp["run_id"].tolist()
        for r, y in zip(rows, resp["angle_height_deg"]):
            assert sig4(r["angle Eq.1 [°]"], y)
            assert sig4(r["relative error [%]"], 100 * abs(y - TARGET) / TARGET)  # the paper's relative error
    costs = by(table_after(text, "## Run costs"), "stage")
    for stage, n in (("pb", 13), ("steepest", 6), ("bbd", 15), ("verify", 3)):
        assert (costs[stage]["profile"], int(costs[stage]["runs"]), int(costs[stage]["ok"]),
                int(costs[stage]["failed"])) == ("tiny", n, n, 0), stage
    assert f"Total: {13 + 6 + 15 + 3} runs" in text


def test_overrides_replace_the_decisions(study, tmp_path, capsys, monkeypatch):
    res = tmp_path / "results"
    shutil.copytree(study["results"], res)
    for key, value in fake_env(tmp_path / "events.log").items():
        monkeypatch.setenv(key, value)
    common = ["--results", str(res), "--profile", "tiny"]
    assert main(["stage", "pb", *common, "--significant", "E,F,G"]) == 0
    assert main(["stage", "steepest", *common, "--best-step", "2"]) == 0
    assert main(["stage", "bbd", *common, "--optimum", "E=0.4,F=0.5,G=0.1"]) == 0
    out = capsys.readouterr().out
    dec = {st: json.loads((res / st / "decisions.json").read_text()) for st in ("pb", "steepest", "bbd")}
    assert dec["pb"]["significant"] == {**dec["pb"]["significant"], "value": ["E", "F", "G"], "automatic": False}
    assert dec["steepest"]["best_step"]["value"] == 2 and not dec["steepest"]["best_step"]["automatic"]
    assert dec["bbd"]["optimum"]["value"] == {"E": 0.4, "F": 0.5, "G": 0.1} and not dec["bbd"]["optimum"]["automatic"]
    assert "given by --significant" in out and "given by --optimum" in out
    # The steepest and Box-Behnken runs of the old factors were moved aside, not overwritten.
    assert len(list((res / "steepest" / "_superseded").iterdir())) == 6
    assert len(lines(tmp_path / "events.log")) == 6 + 15  # pb was done: only the new designs ran


def test_a_stage_needs_the_earlier_stages(tmp_path, capsys):
    assert main(["stage", "bbd", "--results", str(tmp_path)]) == 2
    assert "run the stage 'steepest' first" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["stage", "pb"], ["model-error", "run", "measured"]])
@pytest.mark.parametrize("opt", [["--threads", "0"], ["--workers", "0"], ["--timeout", "-1"]])
def test_a_bad_run_option_writes_nothing(tmp_path, capsys, argv, opt):
    assert main([*argv, "--results", str(tmp_path), *opt]) == 2
    assert opt[0] + ":" in capsys.readouterr().err
    assert not any(p.is_file() for p in tmp_path.rglob("*"))


def test_failed_runs_stop_the_chain_and_the_report_says_so(tmp_path):
    events = tmp_path / "events.log"
    p = run_all(tmp_path / "results", events, FAKE_REPOSE_FAIL="pb_04=blowup")
    assert p.returncode == 1
    assert "pb_04" in p.stderr and "blow_up_nonfinite_energy" in p.stderr
    assert len(lines(events)) == 13                          # the others ran; nothing after pb
    text = (tmp_path / "results" / "report.md").read_text()
    pb = by(table_after(text, "## Run costs"), "stage")["pb"]
    assert (pb["profile"], pb["runs"], pb["ok"], pb["failed"]) == ("tiny", "13", "12", "1")
    resp = pd.read_csv(tmp_path / "results" / "pb" / "responses.csv")
    assert resp.set_index("run_id").at["pb_04", "status"] == "failed"


def test_run_all_help_lists_the_options():
    p = subprocess.run(["bash", str(RUN_ALL), "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0
    for opt in ("--profile", "--workers", "--target", "--stop-after", "--significant", "--best-step", "--optimum",
                "--timeout", "--scheduler", "--set"):
        assert opt in p.stdout, opt
    p = subprocess.run(["bash", str(RUN_ALL), "--stop-after", "nowhere"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "not a stage" in p.stderr


def test_box_behnken_levels_stay_inside_the_allowed_ranges():
    from analysis.study.stages.bbd import levels

    # Best step 1 of a 3-step path: one step down would put G (mu_r_qq) at -0.02.
    steepest = {"factors": ["E", "G"], "parameters": ["mu_s_qq", "mu_r_qq"], "best_step": 1, "steps": 3,
                "increment": {"E": 0.23, "G": 0.07}}
    path = pd.DataFrame({"step": [1, 2, 3], "mu_s_qq": [0.24, 0.47, 0.70], "mu_r_qq": [0.05, 0.12, 0.19]})
    symbols, low, high, d = levels(steepest, path, automatic=True)
    assert low == pytest.approx([0.01, 0.025]) and high == pytest.approx([0.47, 0.075])  # E: one step fits
    assert "narrowed G to +-0.025" in d["reason"] and "E to" not in d["reason"] and d["automatic"]
    assert "beyond the end of the path" in d["reason"]


def test_run_all_forwards_its_options_to_the_chain():
    # run_all.sh declares no option of its own: its help is the chain's, word for word.
    text = RUN_ALL.read_text()
    assert 'exec "$ROOT/.venv/bin/python" -m analysis chain "$@"' in text and "case " not in text
    ours = subprocess.run(["bash", str(RUN_ALL), "--help"], capture_output=True, text=True, timeout=120)
    chain = subprocess.run([sys.executable, "-m", "analysis", "chain", "--help"], capture_output=True, text=True,
                           timeout=120)
    assert ours.returncode == chain.returncode == 0 and ours.stdout == chain.stdout
