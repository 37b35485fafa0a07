"""Plackett–Burman screening against the paper, hand-computed cases and planted effects.

Reference values are the paper's (Table 4, named), hand computations written out in the test
(effects as mean(+) − mean(−) with numpy, SS = N·effect²/4, t and F by their definitions), and
p-values and t quantiles from closed forms or ``tests/hand_stats.py``, never from the scipy
call the code makes.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pyDOE3
import pytest

from analysis.stats import screening
from analysis.errors import InputError
from analysis.tables import read_table
from tests.hand_stats import t_upper_quantile

DATA = Path(__file__).parent / "data"
FACTORS = list("ABCDEFGH")

# Source: paper, Table 4 (effect, sum of squares, contribution %, rank).
TABLE4 = {
    "A": (-0.14, 0.06, 0.01, 8), "B": (0.48, 0.69, 0.10, 7), "C": (-1.62, 8.22, 1.16, 6),
    "D": (-1.80, 9.77, 1.38, 5), "E": (10.79, 349.16, 49.14, 1), "F": (3.62, 39.28, 5.53, 3),
    "G": (9.21, 254.56, 35.82, 2), "H": (2.19, 14.41, 2.03, 4),
}


def test_table4_from_table3_as_analysed():
    """Table 3 with run 2 at 46.34° (not the printed 36.34°) gives Table 4 to the printed digits.

    SS = N·effect²/4 with N = 12 (the factorial runs; N = 13 would give E 378.3);
    contribution % = SS / total corrected SS of all 13 runs (710.59), the centre point included.
    One printed figure disagrees: C's effect is printed -1.62 but is -1.655, which is what
    its printed sum of squares 8.22 = 3·1.655² implies (3·1.62² = 7.87).
    """
    r = screening.screen(read_table(DATA / "paper_table3_pb_analysed.csv"), "angle_deg")
    assert r["total_sum_sq"] == pytest.approx(710.59, abs=0.005)
    for s, (effect, ss, pct, rank) in TABLE4.items():
        e = r["effects"][s]
        if s != "C":
            # 0.0051: D is -1.805, printed -1.80 (a half rounded down)
            assert e["effect"] == pytest.approx(effect, abs=0.0051), s
        assert e["sum_sq"] == pytest.approx(ss, abs=0.005), s
        assert e["contribution_pct"] == pytest.approx(pct, abs=0.005), s
        assert e["rank"] == rank, s
    assert r["effects"]["C"]["effect"] == pytest.approx(-1.655, abs=0.001)
    assert 3 * 1.62**2 == pytest.approx(7.87, abs=0.01)  # not Table 4's 8.22
    # E and G are significant with the dummy error; F (the paper says significant) has p = 0.060.
    assert r["significant"] == ["E", "G"]
    assert r["effects"]["F"]["p_value"] == pytest.approx(0.0600, abs=0.0005)


def test_table4_by_hand():
    """The figures above that are not printed in Table 4 (C's −1.655, the total 710.59, F's
    p = 0.060) were first read off the code; recomputed here by hand from Table 3 as analysed,
    they are right, and so is every effect, SS and contribution the code gives.

    effect = mean(y | +1) − mean(y | −1) over the 12 factorial runs; SS = 12·effect²/4; total =
    corrected SS of all 13 runs; error = the dummies J, K, L: MS_E = (SS_J + SS_K + SS_L)/3 on 3 df
    (the single centre run adds no pure-error df); t = effect / √(4·MS_E/12); two-sided p with
    3 df from the closed form F(t) = 1/2 + (1/π)·(t/(√3(1 + t²/3)) + arctan(t/√3)).
    """
    t = pd.read_csv(DATA / "paper_table3_pb_analysed.csv")
    fac = t[(t[FACTORS] != 0).any(axis=1)]
    y = fac["angle_deg"].to_numpy()
    effect = {s: y[fac[s] > 0].mean() - y[fac[s] < 0].mean() for s in FACTORS + ["J", "K", "L"]}
    ss = {s: 12 * e**2 / 4 for s, e in effect.items()}
    total = float(((t["angle_deg"] - t["angle_deg"].mean()) ** 2).sum())
    ms_e = (ss["J"] + ss["K"] + ss["L"]) / 3
    se = np.sqrt(4 * ms_e / 12)

    def p3(tv: float) -> float:
        a = abs(tv)
        return 2 * (1 - (0.5 + (a / (np.sqrt(3) * (1 + a * a / 3)) + np.arctan(a / np.sqrt(3))) / np.pi))

    assert total == pytest.approx(710.59, abs=0.005)
    assert effect["C"] == pytest.approx(-1.655, abs=0.001)
    assert p3(effect["F"] / se) == pytest.approx(0.0600, abs=0.0005)
    assert p3(3.182) == pytest.approx(0.05, abs=1e-4)  # the closed form at the t table's 3.182
    r = screening.screen(read_table(DATA / "paper_table3_pb_analysed.csv"), "angle_deg")
    assert r["total_sum_sq"] == pytest.approx(total, rel=1e-12)
    assert r["error"]["df"] == 3 and r["error"]["mean_sq"] == pytest.approx(ms_e, rel=1e-12)
    for s in FACTORS:
        e = r["effects"][s]
        assert e["effect"] == pytest.approx(effect[s], abs=1e-12), s
        assert e["sum_sq"] == pytest.approx(ss[s], rel=1e-12), s
        assert e["contribution_pct"] == pytest.approx(100 * ss[s] / total, rel=1e-12), s
        assert e["t"] == pytest.approx(effect[s] / se, rel=1e-12), s
        assert e["p_value"] == pytest.approx(p3(effect[s] / se), abs=1e-12), s
    order = sorted(FACTORS, key=lambda s: -abs(effect[s]))
    assert [r["effects"][s]["rank"] for s in order] == list(range(1, 9))


def test_table3_as_printed_differs_from_table4_by_one_response():
    """As printed, Table 3 does not give Table 4: every effect is off by exactly ±10/6,
    with the sign of run 2's coded level, i.e. the paper's analysis used 46.34° for run 2."""
    r = screening.screen(read_table(DATA / "paper_table3_pb.csv"), "angle_deg")
    run2 = pd.read_csv(DATA / "paper_table3_pb.csv").iloc[1]
    for s, (effect, *_rest) in TABLE4.items():
        if s == "C":
            effect = -1.655  # see above
        shift = effect - r["effects"][s]["effect"]
        assert shift == pytest.approx(run2[s] * 10 / 6, abs=0.006), s
    # As printed, E's effect is 9.12, not 10.79. By hand: mean of the six E = +1 runs minus the
    # six E = −1 runs of the printed table (first read off the code; recomputed, right).
    printed = pd.read_csv(DATA / "paper_table3_pb.csv")
    e_by_hand = printed.loc[printed["E"] > 0, "angle_deg"].mean() - printed.loc[printed["E"] < 0, "angle_deg"].mean()
    assert e_by_hand == pytest.approx(9.1217, abs=1e-4)
    assert r["effects"]["E"]["effect"] == pytest.approx(e_by_hand, abs=1e-12)


def test_hand_computed_2x2():
    # Hand computation: 2^2 with the AB column as the only dummy.
    #  A  B  y:  -1 -1 10 | +1 -1 14 | -1 +1 12 | +1 +1 20
    # effect A = (14+20)/2 - (10+12)/2 = 6, B = 4, AB = (10+20)/2 - (14+12)/2 = 2;
    # SS = 4·e²/4: 36, 16, 4 (sum 56 = total SS); MS_E = 4 on 1 df;
    # t_A = 6/√(4·4/4) = 3, p = 2·P(t_1 > 3) = 0.2048; contribution A = 36/56.
    t = pd.DataFrame({"A": [-1, 1, -1, 1], "B": [-1, -1, 1, 1], "AB": [1, -1, -1, 1], "y": [10, 14, 12, 20]})
    t = t.rename(columns={"AB": "Z"})
    r = screening.screen(t, "y", factors=["A", "B"], dummies=["Z"])
    a, b = r["effects"]["A"], r["effects"]["B"]
    assert (a["effect"], b["effect"], r["dummies"]["Z"]["effect"]) == pytest.approx((6, 4, 2))
    assert (a["sum_sq"], b["sum_sq"]) == pytest.approx((36, 16))
    assert a["contribution_pct"] == pytest.approx(100 * 36 / 56)
    assert r["error"] == pytest.approx({"sum_sq": 4, "df": 1, "mean_sq": 4})
    assert a["t"] == pytest.approx(3.0)
    # 1 df (Cauchy): P(|T| > 3) = 1 − 2·arctan(3)/π = 0.20483
    assert a["p_value"] == pytest.approx(1 - 2 * np.arctan(3) / np.pi, rel=1e-12)
    assert a["p_value"] == pytest.approx(0.2048, abs=1e-4)
    assert (a["rank"], b["rank"]) == (1, 2)


def test_hand_computed_curvature():
    # 2^2 (y 10, 14, 12, 20; factorial mean 14) + 2 centres at 17 and 19 (mean 18):
    # SS_curv = 4·2·(18-14)²/6 = 21.333; error = dummy AB SS 4 (1 df) + pure error 2 (1 df) -> MS 3;
    # F = 7.111 on (1, 2) df; F(1, 2) = T²_2 and P(|T_2| > t) = 1 − t/√(2 + t²): t = 8/3 -> p = 0.11655.
    t = pd.DataFrame({"A": [-1, 1, -1, 1, 0, 0], "B": [-1, -1, 1, 1, 0, 0], "Z": [1, -1, -1, 1, 0, 0],
                      "y": [10, 14, 12, 20, 17, 19]})
    c = screening.screen(t, "y", ["A", "B"], ["Z"])["curvature"]
    assert c["difference"] == pytest.approx(4) and c["centre_mean"] == pytest.approx(18)
    assert c["sum_sq"] == pytest.approx(64 / 3)
    assert c["F"] == pytest.approx(64 / 9)
    assert c["p_value"] == pytest.approx(1 - (8 / 3) / np.sqrt(2 + 64 / 9), rel=1e-10)
    assert c["p_value"] == pytest.approx(0.11655, abs=1e-5)


def test_lenth_hand_computed():
    # |e| = 10, 8, 1, 1, .5, 2, .5: median 1 -> s0 = 1.5; keep |e| < 3.75: 1, 1, .5, 2, .5 -> median 1;
    # PSE = 1.5, d = 7/3, ME = t(0.975; 7/3)·1.5; SME = t(γ; 7/3)·1.5, γ = (1 + 0.95^(1/7))/2
    # (Lenth 1989). The quantiles of the non-integer 7/3 df from tests/hand_stats.py: t(0.975; 7/3) = 3.764
    r = screening.lenth(np.array([10, -8, 1, -1, 0.5, 2, -0.5]), alpha=0.05)
    assert r["pse"] == pytest.approx(1.5)
    assert r["df"] == pytest.approx(7 / 3)
    q = t_upper_quantile(0.025, 7 / 3)
    assert 3.182 < q < 4.303  # between the t table's 3 and 2 df values
    assert r["me"] == pytest.approx(q * 1.5, rel=1e-7)
    gamma = (1 + 0.95 ** (1 / 7)) / 2
    assert r["sme"] == pytest.approx(t_upper_quantile(1 - gamma, 7 / 3) * 1.5, rel=1e-7)


# ---------------------------------------------------------------- planted effects
PB = pyDOE3.pbdesign(11)  # A-H + J, K, L
NAMES = FACTORS + ["J", "K", "L"]


def _pb_response(rng: np.random.Generator, effects: dict[str, float], n_centre: int = 3,
                 centre_shift: float = 0.0, sigma: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    x = np.vstack([PB, np.zeros((n_centre, 11))])
    y = 30 + sum(e / 2 * x[:, NAMES.index(s)] for s, e in effects.items()) + rng.normal(0, sigma, len(x))
    y[len(PB):] += centre_shift
    return x, y


def test_planted_effect_of_a_factor_the_paper_called_insignificant_is_found():
    # A (Poisson's ratio of quinoa) was the least important in the paper; plant an effect of 6σ on it.
    rng = np.random.default_rng(11)
    found, others, n = 0, 0, 200
    for _ in range(n):
        x, y = _pb_response(rng, {"A": 6.0, "E": 10.0})
        r = screening.screen_arrays(x, y, NAMES, 3, 0.05)
        found += r["significant"][:2] == ["E", "A"] or r["significant"][:2] == ["A", "E"]
        others += len(set(r["significant"]) - {"A", "E"})
    assert found / n > 0.95
    rate = others / (6 * n)
    assert rate < 0.05 + 3 * np.sqrt(0.05 * 0.95 / (6 * n))


def test_planted_centre_point_off_the_plane_is_found():
    rng = np.random.default_rng(12)
    hits = sum(screening.screen_arrays(*_pb_response(rng, {"E": 10.0}, 3, centre_shift=4.0), NAMES, 3)
               ["curvature"]["significant"] for _ in range(200))
    assert hits / 200 > 0.9


def test_nothing_planted_false_positive_rates_match_alpha():
    """Under pure noise each t-test and the curvature test reject at rate α (exact t/F tests);
    Lenth's individual ME is conservative (rate ≤ α). 400 seeds × 8 factors."""
    rng = np.random.default_rng(13)
    n, alpha = 400, 0.05
    t_hits = lenth_hits = curv_hits = 0
    for _ in range(n):
        r = screening.screen_arrays(*_pb_response(rng, {}, n_centre=2), NAMES, 3, alpha)
        t_hits += len(r["significant"])
        lenth_hits += len(r["lenth"]["significant"])
        curv_hits += r["curvature"]["significant"]
    se_t = np.sqrt(alpha * (1 - alpha) / (8 * n))
    assert abs(t_hits / (8 * n) - alpha) < 3 * se_t
    assert lenth_hits / (8 * n) < alpha + 3 * se_t
    se_c = np.sqrt(alpha * (1 - alpha) / n)
    assert abs(curv_hits / n - alpha) < 3 * se_c


def test_without_error_df_significance_falls_back_to_lenth():
    rng = np.random.default_rng(3)
    x, y = _pb_response(rng, {"E": 12.0, "G": 9.0}, n_centre=1, sigma=0.5)
    t = pd.DataFrame(x, columns=NAMES).assign(y=y)
    r = screening.screen(t, "y", factors=NAMES, dummies=[])
    assert r["error"]["df"] == 0
    assert r["effects"]["E"]["p_value"] != r["effects"]["E"]["p_value"]  # NaN
    assert r["significant"] == r["lenth"]["significant"]
    assert r["significant"][:2] == ["E", "G"]
    assert "Lenth" in r["significance_basis"]


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.assign(E=t["E"].replace(1, 0.5)), "coded column 'E'.*allowed are -1, 0 and \\+1"),
    (lambda t: t.assign(E=t["E"].astype(object).where(t.index != 2, "high")), "column 'E', row 3"),
    (lambda t: t.assign(angle_deg=t["angle_deg"].where(t.index != 4)), "row 5 .*blank"),
    (lambda t: t.drop(columns="K"), None),  # K simply not a dummy then: still valid
    (lambda t: t.assign(A=np.where(t.index == 0, 0, t["A"])), "mixes 0 with"),
    (lambda t: t.iloc[[0, 1, 2, 3, 4]], "too few runs|unbalanced"),
])
def test_malformed_tables_raise(edit, message):
    t = edit(read_table(DATA / "paper_table3_pb_analysed.csv"))
    if message is None:
        assert screening.screen(t, "angle_deg")["dummy_columns"] == ["J", "L"]
        return
    with pytest.raises(InputError, match=message):
        screening.screen(t, "angle_deg")


def test_non_orthogonal_columns_raise():
    t = pd.DataFrame({"A": [-1, 1, -1, 1], "B": [-1, 1, 1, -1], "C": [-1, 1, -1, 1], "y": [1, 2, 3, 4.0]})
    with pytest.raises(InputError, match="'A' and 'C' are not orthogonal"):
        screening.screen(t, "y", dummies=[])


def test_effects_table_is_tidy_and_ranked():
    # The order is Table 4's ranks (sourced): E 1, G 2, F 3, H 4, D 5, C 6, B 7, A 8.
    r = screening.screen(read_table(DATA / "paper_table3_pb_analysed.csv"), "angle_deg")
    t = screening.effects_table(r)
    assert list(t["symbol"]) == sorted(TABLE4, key=lambda s: TABLE4[s][3]) == ["E", "G", "F", "H", "D", "C", "B", "A"]
    assert list(t["rank"]) == list(range(1, 9))
    assert t["contribution_pct"].dtype == float
