"""The settled-bed benchmark (``benchmarks/bench_settled_bed.py``): its pure-Python parts.

No simulation runs here (the YADE and LIGGGHTS runs are the benchmark itself; stand-ins
for both executables check that they run in the work folder): the
lattice fits the cylinder without overlaps, the LIGGGHTS input carries the study's
coefficients, the log parser reads LIGGGHTS 3.8's timing lines, and a missing
LIGGGHTS executable is skipped with a message instead of failing.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from analysis.contract import params
from benchmarks import bench_settled_bed as B

SCRIPT = Path(B.__file__)

# LIGGGHTS 3.8.0 (Debian bookworm) output of one timed run, shortened.
LOG = """BENCH_INSERTED 1800
BENCH_SETTLED below=2 ken=6.1e-05 step=54601
BENCH_TIMED 0
Loop time of 0.262363 on 1 procs for 500 steps with 1800 atoms, finish time Sat Dec 12 10:29:14 2026


Pair  time (%) = 0.0257317 (9.80767)
Neigh time (%) = 0 (0)
Comm  time (%) = 3.4013e-05 (0.0129641)
Outpt time (%) = 0.00887543 (3.38288)
Other time (%) = 0.227722 (86.7965)
BENCH_TIMED 1
Loop time of 0.25 on 1 procs for 500 steps with 1800 atoms, finish time Sat Dec 12 10:29:15 2026
Pair  time (%) = 0.025 (10.0)
Other time (%) = 0.225 (90.0)
BENCH_END ken=7.0e-05
"""


def test_parse_log_reads_timed_runs_and_split():
    log = B.parse_liggghts_log(LOG)
    assert log["timed"] == [(0.262363, 500, 1800), (0.25, 500, 1800)]
    assert log["split_pct"] == {"Pair": 10.0, "Other": 90.0}
    assert log["inserted_atoms"] == 1800
    assert "below=2" in log["settled_line"]


@pytest.mark.parametrize("grains", [300, 3000])
def test_lattice_fits_cylinder_without_overlap(grains):
    case = B.Case(grains=grains)
    p = B_params(case)
    geo = B.geometry(case, p)
    pts = B.lattice_points(case, geo)
    assert len(pts) == grains
    # bounding spheres inside the 48-gon and above the floor
    r_in = geo["R"] * math.cos(math.pi / 48)
    assert all(math.hypot(x, y) + geo["rb"] < r_in and z - geo["rb"] > 0 for x, y, z in pts)
    assert max(z for _, _, z in pts) + geo["rb"] < geo["wall_height"]
    # neighbours in one layer are more than a bounding diameter apart
    layer0 = sorted(pt for pt in pts if pt[2] == pts[0][2])
    dmin = min(math.dist(a, b) for a, b in zip(layer0, layer0[1:]))
    assert dmin > 2 * geo["rb"]


def B_params(case):
    return params.resolve(B.study_params(case, params.TABLE2_MIDDLE))


def test_liggghts_input_carries_study_coefficients():
    case = B.Case(grains=300, steps=123, repeats=2)
    p = B_params(case)
    tpl = [((0.1e-3 * k, 0.0, 0.0), 0.55e-3) for k in range(6)]
    text = B.liggghts_input(case, p, B.geometry(case, p), tpl, 1.7e-6)
    assert "pair_style gran model hertz tangential history rolling_friction cdt" in text
    assert "coefficientRestitution peratomtypepair 2 0.38 0.5 0.5 0.5" in text
    assert "coefficientFriction peratomtypepair 2 0.47 0.49 0.49 0.49" in text
    assert "coefficientRollingFriction peratomtypepair 2 0.12 0.11 0.11 0.11" in text
    assert "youngsModulus peratomtype 2.000000e+07 1.200000e+08" in text
    # settling at settle_dt_factor x dt, then dt from the warm-up on
    head, tail = text.split('print "BENCH_SETTLED')
    assert "timestep 7.860000e-06" in head and "timestep 3.930000e-06" not in head
    assert tail.index("timestep 3.930000e-06") < tail.index("run 500") < tail.index("BENCH_TIMED")
    assert "timestep 7.86" not in tail
    assert text.count("run 123") == 2 and text.count("BENCH_TIMED") == 2
    # the settling loop covers settle_max_s at the settling step: 0.3 s / 7.86 us / 1000
    assert "variable n loop 39" in text
    seed = int(text.split("insert/pack seed ")[1].split()[0])
    assert seed > 10000 and all(seed % d for d in range(2, math.isqrt(seed) + 1))


def test_settle_at_dt_factor_one_uses_dt_throughout():
    case = B.Case(grains=300, settle_dt_factor=1.0)
    p = B_params(case)
    text = B.liggghts_input(case, p, B.geometry(case, p), [((0.0, 0.0, 0.0), 0.55e-3)], 1.7e-6)
    assert text.count("timestep 3.930000e-06") == 2 and "variable n loop 77" in text


def test_bad_settle_dt_factor_is_refused():
    with pytest.raises(SystemExit) as e:
        B.main(["--settle-dt-factor", "0", "--out", "-"])
    assert e.value.code == 2


def test_missing_liggghts_is_skipped(tmp_path):
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    cp = subprocess.run([sys.executable, str(SCRIPT), "--codes", "liggghts", "--liggghts", "/nonexistent/liggghts",
                         "--grains", "10", "--out", "out", "--workdir", "work", "--json"],
                        capture_output=True, text=True, cwd=cwd)
    assert cp.returncode == 0, cp.stderr
    tmp_path = cwd / "out"
    rep = json.loads(cp.stdout[cp.stdout.index("{"):])
    assert "not found" in rep["codes"][0]["skipped"]
    assert rep["ratio_yade_over_liggghts_per_step"] is None
    saved = json.loads((tmp_path / "settled_bed_10.json").read_text())
    assert saved["machine"]["nproc"] >= 1 and saved["command"]


def test_help():
    cp = subprocess.run([sys.executable, str(SCRIPT), "--help"], capture_output=True, text=True)
    assert cp.returncode == 0 and "--grains" in cp.stdout and "LIGGGHTS" in cp.stdout


# A stand-in for LIGGGHTS: like the real one it writes log.liggghts where it runs (the
# stray log.liggghts once found in the repository root), prints the markers and
# "Loop time" lines of the timed runs, and calls cpu.sh (its comm is "liggghts").
FAKE_LIGGGHTS = """#!/bin/sh
echo "LIGGGHTS (Version LIGGGHTS-PUBLIC 3.8.0, fake)" > log.liggghts
grep -q "^timestep" in.bench || exit 3
echo "BENCH_INSERTED 12"
echo "BENCH_SETTLED below=2 ken=5.0e-05 step=3000"
for k in 0 1 2; do
  sh cpu.sh before $k
  echo "BENCH_TIMED $k"
  echo "Loop time of 0.$((k + 1)) on 1 procs for 50 steps with 12 atoms"
  echo "Pair  time (%) = 0.05 (50.0)"
  sh cpu.sh after $k
done
echo "BENCH_END ken=6.0e-05"
"""


def test_liggghts_runs_in_workdir_and_is_parsed(tmp_path, monkeypatch):
    exe = tmp_path / "bin" / "liggghts"
    exe.parent.mkdir()
    exe.write_text(FAKE_LIGGGHTS)
    exe.chmod(0o755)
    tpl = {"template": [[[0.0, 0.0, 0.0], 0.55e-3], [[1e-3, 0.0, 0.0], 0.55e-3]], "grain_mass": 1.7e-6}
    monkeypatch.setattr(B, "yade_template", lambda case, workdir: tpl)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    case = B.Case(grains=6, steps=50, repeats=3, warmup=0)
    res = B.run_liggghts(case, str(exe), tmp_path / "work")
    assert "error" not in res, res
    assert list(cwd.iterdir()) == []
    assert (tmp_path / "work" / "liggghts" / "log.liggghts").exists()
    assert res["wall_s"] == [0.1, 0.2, 0.3] and res["median_steps_per_s"] == pytest.approx(250.0)
    assert res["grains"] == 6 and res["settle"]["settled"] and res["settle"]["ke_norm"] == 5e-05
    assert res["cpu_s"] is not None and len(res["cpu_s"]) == 3 and all(c >= 0 for c in res["cpu_s"])
    assert res["split_pct"] == {"Pair": 50.0}


def test_yade_worker_runs_in_workdir(tmp_path, monkeypatch):
    fake = tmp_path / "python3"
    fake.write_text('#!/bin/sh\ntouch stray.txt\nwhile [ "$1" != "--out" ]; do shift; done\n'
                    'echo \'{"code": "yade", "median_steps_per_s": 1.0}\' > "$2"\n')
    fake.chmod(0o755)
    monkeypatch.setattr(B, "YADE_PYTHON", fake)
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    monkeypatch.chdir(cwd)
    (tmp_path / "work").mkdir()
    res = B.run_yade(B.Case(grains=6), None, False, tmp_path / "work")
    assert res["median_steps_per_s"] == 1.0
    assert list(cwd.iterdir()) == [] and (tmp_path / "work" / "stray.txt").exists()


def test_cpu_times_from_schedstat_ns_else_ticks(tmp_path):
    f = tmp_path / "cpu.txt"
    tick = B.os.sysconf("SC_CLK_TCK")
    f.write_text("before 0 100 1000000000\nafter 0 150 3500000000\nbefore 1 150 3500000000\nafter 1 160 4000000000\n")
    assert B.read_cpu_ticks(f, 2) == pytest.approx([2.5, 0.5])
    f.write_text(f"before 0 100 nan\nafter 0 {100 + 2 * tick} nan\n")
    assert B.read_cpu_ticks(f, 1) == pytest.approx([2.0])
    # a run shorter than the clock's resolution: no CPU figure rather than a division by zero
    f.write_text("before 0 100 nan\nafter 0 100 nan\n")
    assert B.read_cpu_ticks(f, 1) is None
    assert B.read_cpu_ticks(f, 2) is None  # a missing repeat
