"""A Dask scheduler whose workers are SLURM jobs, for ``./run_all.sh --scheduler ADDRESS``.

An example, not part of the default install: it needs ``dask-jobqueue`` in the project's
venv (``.venv/bin/python -m pip install dask-jobqueue==0.9.0``; tried with the pinned
dask/distributed 2026.8.0 of requirements.txt). Run it on the login node, from the
project folder on the shared file system, and leave it running:

    .venv/bin/python docs/examples/slurm_cluster.py --queue compute --account myproject --jobs 15

It prints the scheduler's address; give that to the driver in another shell:

    ./run_all.sh --scheduler tcp://LOGIN-NODE:8786

Each SLURM job is one Dask worker with one thread and one core: it runs one design row at
a time (one ``repose.py`` process, single-threaded). docs/study.md "On a cluster" says how
run folders, resume and checkpoints behave.
"""
from __future__ import annotations

import argparse
import time


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--queue", required=True, help="SLURM partition (sbatch -p)")
    ap.add_argument("--account", default=None, help="SLURM account (sbatch -A)")
    ap.add_argument("--jobs", type=int, default=15, help="workers (15: the largest stage, Box-Behnken)")
    ap.add_argument("--walltime", default="24:00:00",
                    help="per job; longer than one run (a full-size run outlasting it resumes from its checkpoint)")
    ap.add_argument("--memory", default="2GB", help="per job (a full-size run peaked at about 540 MB)")
    ap.add_argument("--interface", default=None,
                    help="network interface the compute nodes reach the login node on (e.g. ib0)")
    ap.add_argument("--port", type=int, default=8786)
    ap.add_argument("--python", default=".venv/bin/python",
                    help="the venv's python, by a path valid on every node")
    ap.add_argument("--print-job-script", action="store_true", help="print the job script and stop")
    args = ap.parse_args()

    from pathlib import Path

    from dask_jobqueue import SLURMCluster

    cluster = SLURMCluster(
        queue=args.queue, account=args.account,
        cores=1, processes=1, memory=args.memory, walltime=args.walltime,
        python=str(Path(args.python).absolute()),
        job_script_prologue=["export OMP_NUM_THREADS=1"],
        interface=args.interface,
        scheduler_options={"port": args.port, "dashboard_address": ":0"},
    )
    if args.print_job_script:
        print(cluster.job_script())
        cluster.close()
        return
    cluster.scale(jobs=args.jobs)
    print(f"scheduler: {cluster.scheduler_address}  ({args.jobs} jobs asked for; Ctrl-C stops them)", flush=True)
    try:
        while True:
            time.sleep(60)
    except KeyboardInterrupt:
        cluster.close()


if __name__ == "__main__":
    main()
