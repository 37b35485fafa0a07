"""The per-run command's log: an earlier attempt whose checkpoint is gone is named, not passed over.

Pure Python (``yade_scripts/repose.py`` loads YADE lazily): the reading of the log is
tested on the log's own line format; ``main`` writes the message from it before a run
without a checkpoint starts again (not run here: a real heap would be needed).
"""
from __future__ import annotations

from pathlib import Path

from analysis.contract import yade_module

repose = yade_module("repose")

# Lines as repose.py writes them (format of Repose.housekeeping and main), from
# results/calibrated_point/calibrated/old_model/paper_s3/yade.log of 2026-12-20.
LOG = """\
[11:10:02] new run: profile mid, 7000 grains, dt = 3.928e-06 s (0.20 T_R), funnel 50-76.0 mm
[11:10:11] t = 0.100 s  step 25460  wall 9 s  generated 301  below outlet 16  in funnel 285  removed 0  KE/(N m g L) = 4.77e+00
[12:52:21] t = 1.000 s  step 254600  wall 5981 s  generated 3001  below outlet 2604  in funnel 289  removed 108  KE/(N m g L) = 1.49e+00
[13:47:37] t = 1.200 s  step 305520  wall 9297 s  generated 3601  below outlet 3184  in funnel 292  removed 125  KE/(N m g L) = 1.14e+00
"""


def test_the_last_progress_line_is_read(tmp_path: Path) -> None:
    log = tmp_path / "yade.log"
    log.write_text(LOG)
    assert repose.last_progress(log) == "t = 1.200 s, step 305520, wall 9297 s"
    # A later resumed segment's lines count the same way: the last one wins.
    with log.open("a") as fh:
        fh.write("[14:00:00] resumed from checkpoint.yade.gz at t = 1.2000 s, step 305520, wall so far 9297 s\n"
                 "[14:20:00] t = 1.250 s  step 318250  wall 10300 s  generated 3751  below outlet 3320\n")
    assert repose.last_progress(log) == "t = 1.250 s, step 318250, wall 10300 s"


def test_nothing_to_report_without_progress(tmp_path: Path) -> None:
    assert repose.last_progress(tmp_path / "absent.log") is None
    only_start = tmp_path / "yade.log"
    only_start.write_text(LOG.splitlines()[0] + "\n")
    assert repose.last_progress(only_start) is None
