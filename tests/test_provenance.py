"""Provenance: the commit behind a stage's stage.json and the report's list of the runs' commits."""
from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

from analysis import provenance as P
from analysis.report.provenance import NOT_RECORDED, provenance_section, run_commits
from analysis.study.config import PbConfig, RunOptions


def test_provenance_names_this_checkout_and_says_unknown_without_git(tmp_path: Path, monkeypatch) -> None:
    here = P.provenance()
    assert re.fullmatch(r"[0-9a-f]{40}", here["commit"]) and isinstance(here["dirty"], bool)
    assert P.provenance(tmp_path) == {"commit": "unknown", "dirty": "unknown"}  # not a git work tree
    monkeypatch.setattr(P._RUNFILES.shutil, "which", lambda name: None)  # git not installed
    assert P.provenance() == {"commit": "unknown", "dirty": "unknown"}


def git(repo: Path, *args: str) -> str:
    env = {"GIT_AUTHOR_NAME": "t", "GIT_AUTHOR_EMAIL": "t@t", "GIT_COMMITTER_NAME": "t",
           "GIT_COMMITTER_EMAIL": "t@t", "PATH": "/usr/bin:/bin"}
    return subprocess.run(["git", "-C", str(repo), *args], check=True, capture_output=True, text=True, env=env).stdout


def test_dirty_means_the_code_differs_not_the_results(tmp_path: Path) -> None:
    """A driver appending to a tracked run log leaves the code clean; a changed, deleted or new code file does not."""
    repo = tmp_path / "repo"
    for rel in ("yade_scripts/repose.py", "analysis/cli.py", "results/study/run.log", "results/study/responses.csv"):
        (repo / rel).parent.mkdir(parents=True, exist_ok=True)
        (repo / rel).write_text("x\n")
    git(repo.parent, "init", "-q", str(repo))
    git(repo, "add", "-A")
    git(repo, "commit", "-q", "-m", "c")
    head = git(repo, "rev-parse", "HEAD").strip()
    assert P.provenance(repo) == {"commit": head, "dirty": False}
    (repo / "results/study/run.log").write_text("x\nmore\n")  # what the driver does to tracked results
    (repo / "results/study/new_run").mkdir()
    (repo / "results/study/new_run/result.json").write_text("{}")
    assert P.provenance(repo) == {"commit": head, "dirty": False}
    (repo / "yade_scripts/repose.py").write_text("y\n")
    assert P.provenance(repo)["dirty"] is True
    git(repo, "checkout", "-q", "--", "yade_scripts/repose.py")
    (repo / "analysis/new_module.py").write_text("z\n")  # new code, not yet committed
    assert P.provenance(repo)["dirty"] is True
    (repo / "analysis/new_module.py").unlink()
    (repo / "analysis/cli.py").unlink()
    assert P.provenance(repo)["dirty"] is True


def run(folder: Path, provenance: dict | None) -> None:
    folder.mkdir(parents=True)
    result = {"status": "ok", "params": {}}
    if provenance is not None:
        result["provenance"] = provenance
    (folder / "result.json").write_text(json.dumps(result))


def test_the_report_lists_each_folders_commits_and_the_runs_without_one(tmp_path: Path) -> None:
    run(tmp_path / "pb" / "pb_01", {"commit": "a" * 40, "dirty": False})
    run(tmp_path / "pb" / "pb_02", {"commit": "a" * 40, "dirty": True})
    run(tmp_path / "pb" / "pb_03", None)  # made before result.json recorded it
    run(tmp_path / "pb" / "_superseded" / "pb_01-20261212T000000Z", {"commit": "b" * 40, "dirty": False})
    run(tmp_path / "yade_test" / "x", {"commit": "c" * 40, "dirty": False})  # not a folder the report shows
    table = run_commits(tmp_path)
    assert table.to_dict("records") == [
        {"folder": "pb", "commit": "a" * 40, "runs": 1},
        {"folder": "pb", "commit": "a" * 40 + " (uncommitted changes)", "runs": 1},
        {"folder": "pb", "commit": NOT_RECORDED, "runs": 1},
    ]
    text = "\n".join(provenance_section(tmp_path))
    assert "Commits of the 3 runs" in text and "1 recorded commit(s); 1 runs were made before" in text
    assert f"| pb | {'a' * 40} | 1 |" in text and "| pb | not recorded | 1 |" in text


def test_a_stage_records_the_commit_that_ran_it(tmp_path: Path, monkeypatch) -> None:
    from analysis.study.stages import common

    monkeypatch.setattr(common, "provenance", lambda: {"commit": "d" * 40, "dirty": False})
    written = {}
    monkeypatch.setattr(common, "write_json", lambda path, obj: written.setdefault(Path(path).name, obj))

    class Result:
        failed: dict = {}
        responses = __import__("pandas").DataFrame({"wall_time_s": [1.0]})

    monkeypatch.setattr(common.driver, "run_design", lambda *a, **k: Result())
    monkeypatch.setattr(common.driver, "summary", lambda *a, **k: "")
    config = PbConfig(results=tmp_path, base_seed=1, run=RunOptions(profile="tiny"))
    common.run_stage_design("pb", __import__("pandas").DataFrame({"run_id": ["pb_01"]}), config)
    assert written["stage.json"]["provenance"] == {"commit": "d" * 40, "dirty": False}


CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model\t\t: 17
model name\t: AMD EPYC
stepping\t: 1
flags\t\t: fpu sse2 avx2 avx512f avx512dq

processor\t: 1
cpu family\t: 6
model name\t: Another CPU
flags\t\t: fpu sse2
"""


def test_a_run_names_the_processor_of_the_first_block(tmp_path: Path) -> None:
    """``runfiles.machine`` reads /proc/cpuinfo's layout (here a copy of this machine's, 2026-12-21)."""
    machine = P._RUNFILES.machine
    info = tmp_path / "cpuinfo"
    info.write_text(CPUINFO)
    got = machine(info)
    assert got["cpu"] == "AMD EPYC (family 25, model 17, stepping 1)" and got["avx512"] is True
    info.write_text(CPUINFO.replace(" avx512f avx512dq", ""))
    assert machine(info)["avx512"] is False
    assert machine(tmp_path / "absent") == {"cpu": "unknown", "cores": machine(info)["cores"], "avx512": "unknown"}
