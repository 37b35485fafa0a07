"""The command-line contract: JSON keys, exit codes and one-line messages for bad input."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from analysis.cli import main
from analysis.paths import ROOT

DATA = Path(__file__).parent / "data"
T3 = DATA / "paper_table3_pb_analysed.csv"
T6 = DATA / "paper_table6_bbd_analysed.csv"
VER = DATA / "paper_verification.csv"


def cli(*args: str) -> subprocess.CompletedProcess:
    """Run ``python -m analysis`` as a user would, from a folder that is not the repo."""
    return subprocess.run([sys.executable, "-m", "analysis", *args], capture_output=True, text=True,
                          cwd="/", env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"}, timeout=120)


def run_main(capsys, *args: str) -> tuple[int, str, str]:
    """The same code path in-process (argparse's own errors exit through SystemExit)."""
    try:
        code = main(list(args))
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def test_screen_json_contract():
    p = cli("screen", str(T3), "--response", "angle_deg", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert set(r["effects"]) == set("ABCDEFGH")
    for e in r["effects"].values():
        assert {"effect", "sum_sq", "contribution_pct", "t", "p_value", "rank"} <= set(e)
    assert r["significant"] == ["E", "G"]
    assert {"pse", "significant"} <= set(r["lenth"])
    assert {"centre_mean", "factorial_mean", "difference", "p_value", "significant"} <= set(r["curvature"])
    assert r["effects"]["E"]["effect"] == pytest.approx(10.79, abs=0.005)


def test_screen_refuses_a_response_the_design_explains_exactly():
    """A factor column as the response leaves no error to test against: exit 2 naming the flag, no traceback."""
    p = cli("screen", str(T3), "--response", "A")
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert p.stderr.startswith("error: --response: the dummy columns and centre points show no error"), p.stderr


def test_rsm_json_contract():
    p = cli("rsm", str(T6), "--response", "angle_deg", "--factors", "E,F,G", "--target", "28.14", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    for key in ("full", "reduced"):
        m = r[key]
        for k in ("terms", "coef_coded", "coef_actual", "anova", "r2", "r2_adj", "r2_pred", "std_dev",
                  "cv_pct", "adeq_precision", "lack_of_fit_p"):
            assert k in m, (key, k)
        assert set(m["anova"]) == set(m["terms"])
        assert set(m["coef_coded"]) == set(m["terms"]) | {"Intercept"} == set(m["coef_actual"])
        for a in m["anova"].values():
            assert {"sum_sq", "df", "F", "p_value"} <= set(a)
    assert "F:G" in r["full"]["terms"] and "F:G" not in r["reduced"]["terms"]
    o = r["optimum"]
    for k in ("E", "F", "G", "predicted", "rule", "prediction_interval", "solution_set"):
        assert k in o
    assert o["predicted"] == pytest.approx(28.14, abs=1e-6)
    assert set(o["solution_set"]) == {"E", "F", "G"}


def test_rsm_reads_a_design_table_by_parameter_names(tmp_path):
    # A design table has coded E/F/G and actual mu_s_qq/...: rsm must use the actual columns.
    design = pd.read_csv(ROOT / "doe_tables" / "bbd.csv")
    paper = pd.read_csv(T6)
    key = ["mu_s_qq", "mu_s_qp", "mu_r_qq"]
    paper = paper.rename(columns=dict(zip("EFG", key))).drop(columns="run_id")
    # match runs by setting; the three centre runs by their order
    paper["k"] = paper.groupby(key).cumcount()
    merged = design.assign(k=design.groupby(key).cumcount()).merge(paper, on=[*key, "k"]).drop(columns="k")
    assert len(merged) == 15
    f = tmp_path / "responses.csv"
    merged.to_csv(f, index=False)
    r = json.loads(cli("rsm", str(f), "--response", "angle_deg", "--factors", "E,F,G", "--json").stdout)
    assert r["reduced"]["coef_actual"]["E"] == pytest.approx(37.88, abs=0.01)
    assert r["coding"]["E"] == {"centre": pytest.approx(0.3), "half_range": pytest.approx(0.1)}


def test_verify_json_contract():
    p = cli("verify", str(VER), "--response", "angle_deg", "--measured", "28.14", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert {"relative_errors_pct", "mean_relative_error_pct", "error_of_mean_pct", "t_test_p"} <= set(r)
    assert len(r["relative_errors_pct"]) == 3


def test_design_cli_writes_table(tmp_path):
    out = tmp_path / "pb.csv"
    p = cli("design", "pb", "--base-seed", "1", "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert len(pd.read_csv(out)) == 13


@pytest.mark.parametrize("args, needle", [
    (["screen", "__T3__", "--response", "nope"], "missing response column 'nope'"),
    (["rsm", "__T6__", "--response", "angle_deg", "--factors", "E,F,Q"], "factor Q"),
    (["verify", "__VER__", "--response", "angle_deg", "--measured", "0"], "non-zero"),
    (["design", "bbd", "--factors", "E,F", "--base-seed", "1", "--out", "/tmp/x.csv"], "at least 3 factors"),
    (["screen", "/nonexistent.csv", "--response", "y"], "no such file"),
])
def test_bad_input_through_a_real_process(args, needle):
    args = [str({"__T3__": T3, "__T6__": T6, "__VER__": VER}.get(a, a)) for a in args]
    p = cli(*args)
    assert p.returncode == 2
    assert "Traceback" not in p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and needle in p.stderr
    assert p.stdout == ""


def _write(tmp_path: Path, df: pd.DataFrame, name: str = "t.csv") -> str:
    f = tmp_path / name
    df.to_csv(f, index=False)
    return str(f)


def _dup_column(path: Path, tmp_path: Path) -> str:
    lines = path.read_text().splitlines()
    head = lines[0].split(",")
    head[2] = head[1]  # two columns with the same name
    f = tmp_path / "dup.csv"
    f.write_text("\n".join([",".join(head), *lines[1:]]) + "\n")
    return str(f)


PB = pd.read_csv(T3)
BB = pd.read_csv(T6)


@pytest.mark.parametrize("make, cmd, needle", [
    # screen
    (lambda d: _dup_column(T3, d), ["screen", "--response", "angle_deg"], "appears more than once"),
    (lambda d: _write(d, PB.drop(columns="E")), ["screen", "--response", "angle_deg", "--factors", "A,E"],
     "missing coded column 'E'"),
    (lambda d: _write(d, PB.assign(B=PB["B"].astype(object).where(PB.index != 6, "lo"))),
     ["screen", "--response", "angle_deg"], "column 'B', row 7 (run_id 7): value 'lo'"),
    (lambda d: _write(d, PB.assign(C=PB["C"].replace(-1, -2))), ["screen", "--response", "angle_deg"],
     "allowed are -1, 0 and +1"),
    (lambda d: _write(d, PB.iloc[:6]), ["screen", "--response", "angle_deg"], "too few runs"),
    (lambda d: _write(d, PB), ["screen", "--response", "angle_deg", "--alpha", "1.5"], "--alpha"),
    (lambda d: _write(d, PB), ["screen", "--response", "angle_deg", "--factors", "A,J"], "both factor and dummy"),
    # rsm
    (lambda d: _dup_column(T6, d), ["rsm", "--response", "angle_deg", "--factors", "E,F,G"], "appears more than once"),
    (lambda d: _write(d, BB.drop(columns="F")), ["rsm", "--response", "angle_deg", "--factors", "E,F,G"],
     "no actual-value column for factor F"),
    (lambda d: _write(d, BB.assign(angle_deg=BB["angle_deg"].astype(object).where(BB.index != 2, "?"))),
     ["rsm", "--response", "angle_deg", "--factors", "E,F,G"], "column 'angle_deg', row 3 (run_id 3)"),
    (lambda d: _write(d, BB.iloc[:8]), ["rsm", "--response", "angle_deg", "--factors", "E,F,G"], "too few runs"),
    (lambda d: _write(d, BB.drop(index=[8, 10])), ["rsm", "--response", "angle_deg", "--factors", "E,F,G"],
     "replicated points"),
    (lambda d: _write(d, BB), ["rsm", "--response", "angle_deg", "--factors", "E,F,G", "--target", "28",
                               "--rule", "reference"], "needs --reference"),
    (lambda d: _write(d, BB), ["rsm", "--response", "angle_deg", "--factors", "E,F,G", "--target", "28",
                               "--rule", "reference", "--reference", "E=0.3,F=0.4"], "one value per factor"),
    (lambda d: _write(d, BB), ["rsm", "--response", "angle_deg", "--factors", "E,E,G"], "more than once"),
    # verify
    (lambda d: _write(d, pd.DataFrame({"angle_deg": [28.1, "x"]})), ["verify", "--response", "angle_deg",
                                                                     "--measured", "28.14"], "row 2"),
    (lambda d: _write(d, pd.DataFrame({"angle_deg": [28.1]})), ["verify", "--response", "angle_deg",
                                                                "--measured", "28.14"], "at least 2"),
    (lambda d: _write(d, pd.DataFrame({"a": [28.1, 28.2]})), ["verify", "--response", "angle_deg",
                                                              "--measured", "28.14"], "missing column"),
    # figures
    (lambda d: _write(d, PB.assign(E=PB["E"] * 0.5)), ["figures", "screen", "--response", "angle_deg",
                                                       "--out", "/tmp/unused_figs"], "coded column 'E'"),
    (lambda d: _write(d, BB.drop(index=[8, 10])), ["figures", "rsm", "--response", "angle_deg", "--factors",
                                                   "E,F,G", "--out", "/tmp/unused_figs"], "replicated points"),
])
def test_malformed_input_is_rejected_with_one_line(tmp_path, capsys, make, cmd, needle):
    table = make(tmp_path)
    # the table goes after the (sub)command words
    words = 2 if cmd[0] == "figures" else 1
    code, out, err = run_main(capsys, *cmd[:words], table, *cmd[words:])
    assert code == 2
    assert len(err.strip().splitlines()) == 1, err
    assert needle in err, err
    assert out == ""


def test_empty_table_and_missing_args(tmp_path, capsys):
    f = tmp_path / "empty.csv"
    f.write_text("run_id,E,F,G,angle_deg\n")
    code, _, err = run_main(capsys, "rsm", str(f), "--response", "angle_deg", "--factors", "E,F,G")
    assert code == 2 and "no rows" in err
    code, _, err = run_main(capsys, "verify", str(VER), "--response", "angle_deg")
    assert code == 2 and "--measured" in err  # argparse: usage line + message, no traceback


def test_design_table_with_responses_screens_end_to_end(tmp_path):
    # design pb -> responses with a planted effect on H (insignificant in the paper) -> screen
    out = tmp_path / "pb.csv"
    assert cli("design", "pb", "--base-seed", "4", "--out", str(out)).returncode == 0
    t = pd.read_csv(out)
    rng = __import__("numpy").random.default_rng(4)
    t["angle_height_deg"] = 28 + 5 * t["E"] + 3 * t["H"] + rng.normal(0, 0.2, len(t))
    t.to_csv(out, index=False)
    p = cli("screen", str(out), "--response", "angle_height_deg", "--json")
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["significant"][:2] == ["E", "H"] and r["dummy_columns"] == ["J", "K", "L"]
    assert r["effects"]["H"]["effect"] == pytest.approx(6, abs=0.5)


def test_json_has_nulls_not_nan_when_lack_of_fit_is_skipped(tmp_path):
    f = tmp_path / "t.csv"
    BB.drop(index=[8, 10]).to_csv(f, index=False)
    p = cli("rsm", str(f), "--response", "angle_deg", "--factors", "E,F,G", "--no-lack-of-fit", "--json")
    assert p.returncode == 0, p.stderr
    assert "NaN" not in p.stdout
    assert json.loads(p.stdout)["full"]["lack_of_fit_p"] is None


# ---------------------------------------------------------------- tables that are not UTF-8
# A probe found it: bytes ff fe 00 (a UTF-16 byte-order mark, as Excel's "Unicode text"
# writes) given as a table ended in a UnicodeDecodeError traceback, exit 1. Every command that
# reads a table through analysis.tables.read_table must refuse it with the file named, exit 2.
PROBE = b"\xff\xfe\x00"


def _utf16(tmp_path: Path, source: Path | None = None, name: str = "utf16.csv") -> str:
    """``source`` (default Table 3) saved as UTF-16 with its byte-order mark: ff fe, then 'r' 00 ..."""
    f = tmp_path / name
    f.write_bytes((source or T3).read_text(encoding="utf-8").encode("utf-16"))
    assert f.read_bytes()[:2] == b"\xff\xfe"
    return str(f)


def test_a_table_that_is_not_utf8_is_refused_through_a_real_process(tmp_path):
    f = tmp_path / "probe.csv"
    f.write_bytes(PROBE)
    p = cli("screen", str(f), "--response", "angle_deg")
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    assert p.stderr.strip().splitlines() == [f"error: {f}: not UTF-8 text (byte 0xff at offset 0); "
                                             "save the table as a UTF-8 CSV file"]


def _model_error_results(tmp_path: Path) -> str:
    """A results folder whose one variant has a UTF-16 responses.csv."""
    d = tmp_path / "results" / "model_error" / "measured"
    d.mkdir(parents=True)
    _utf16(d, name="responses.csv")
    (d / "variant.json").write_text(json.dumps({"source": "test", "settings": {}, "factors": {}, "profile": "x"}))
    return str(tmp_path / "results")


# command words; "@" is replaced by the UTF-16 file (the argument that names the table)
NOT_UTF8 = [
    ["screen", "@", "--response", "angle_deg"],
    ["rsm", "@", "--response", "angle_deg", "--factors", "E,F,G"],
    ["verify", "@", "--response", "angle_deg", "--measured", "28.14"],
    ["figures", "screen", "@", "--response", "angle_deg", "--out", "OUT"],
    ["figures", "steepest", "@", "--response", "angle_deg", "--measured", "28.14", "--out", "OUT"],
    ["figures", "rsm", "@", "--response", "angle_deg", "--factors", "E,F,G", "--out", "OUT"],
    ["figures", "rsm", str(T6), "--response", "angle_deg", "--factors", "E,F,G", "--factors-csv", "@",
     "--out", "OUT"],
    ["design", "pb", "--base-seed", "1", "--out", "OUT/pb.csv", "--factors-csv", "@"],
    ["design", "bbd", "--factors", "E,F,G", "--base-seed", "1", "--out", "OUT/bbd.csv", "--factors-csv", "@"],
    ["run", "@", "--out", "OUT", "--profile", "tiny"],
    ["calibrate", "--target", "28.14", "--out", "OUT/cal", "--factors-csv", "@"],
    ["model-error", "summary", "--results", "RESULTS"],
]


def _command_id(words: list[str]) -> str:
    """e.g. 'figures rsm --factors-csv': the command words, and the option that names the table."""
    head = [w for w in words[:2] if w[0] not in "@-/"]
    return " ".join(head + [w for i, w in enumerate(words[:-1]) if words[i + 1] == "@" and w.startswith("--")])


@pytest.mark.parametrize("words", NOT_UTF8, ids=_command_id)
def test_every_command_refuses_a_table_that_is_not_utf8(tmp_path, capsys, words):
    bad = _utf16(tmp_path)
    out = tmp_path / "out"
    results = _model_error_results(tmp_path) if "RESULTS" in words else ""
    argv = [bad if w == "@" else w.replace("OUT", str(out)) if "OUT" in w else results if w == "RESULTS" else w
            for w in words]
    named = bad if "@" in words else str(Path(results) / "model_error" / "measured" / "responses.csv")
    code, stdout, err = run_main(capsys, *argv)
    assert code == 2, err
    assert err == f"error: {named}: not UTF-8 text (byte 0xff at offset 0); save the table as a UTF-8 CSV file\n"
    assert stdout == ""
    assert not out.exists() or not any(p.is_file() for p in out.rglob("*"))  # nothing written


# These two read their CSVs with their own readers (study/discrepancy_io.py `read_cells`, measured.py
# `load_measured`), which decode through analysis.tables.read_utf8 like read_table.
@pytest.mark.parametrize("words", [
    ["discrepancy", "--measured", "@", "--simulated", "@"],
    ["model-error", "summary", "--results", "RESULTS", "--measured", "@"],
], ids=["discrepancy", "model-error --measured"])
def test_commands_with_their_own_csv_reader_refuse_a_table_that_is_not_utf8(tmp_path, capsys, words):
    bad = _utf16(tmp_path)
    argv = [bad if w == "@" else str(tmp_path / "results") if w == "RESULTS" else w for w in words]
    code, _, err = run_main(capsys, *argv)
    assert code == 2 and f"{bad}: not UTF-8" in err
