"""Cost of the rolling pass on a heap: every step against every 20 and none, or EDEM's torque's.

Usage (Debian's python3, module form of yade: no network port)::

    /usr/bin/python3 yade_scripts/bench_rolling_fix.py CHECKPOINT PARAMS.json \
        [--steps 200] [--repeats 5] [--rings N] [--set spring|edem]

``--set edem``: the study's rolling (EDEM's torque, ``rolling_model`` 2) with its pass every
step and every 2nd step, the spring's pass every step and no pass at all, the variants in
turn within each repeat; prints the median CPU per step and each variant's CPU over
``none``'s, taken within each repeat (the same load) and then the median.  The rest of this
text is the default set, the spring's (``rolling_model`` 0):

CHECKPOINT is the ``checkpoint.yade.gz`` of a full-size repose run (for example one
saved by a run that was stopped before it finished), PARAMS.json its ``params.json``.
The scene is loaded once; for each variant the study's engines are built with
``quinoa.Model.engines`` -- the pass (``Model.fix_rolling`` over every real contact) run
right after the interaction loop every 1 or 20 steps, or not at all, or (``visit_only``)
a pass that reads every contact as the fix does and changes nothing: the part of the
pass's cost that only finds the contacts to correct -- and
``--steps`` steps are timed, the variants in turn, ``--repeats`` times (the same scene
and load for all; the scene moves on between repeats, so each repeat times a slightly
later heap).  Prints one JSON object: median wall and CPU seconds per step of each
variant and the ratios to ``none`` and to ``every_20`` (the pass's period before it ran every step); on
a loaded machine the CPU figures are the ones to read.  It also prints the pass's own CPU
per step as the runs count it (``rolling_fix_cpu_s``, a ``process_time`` around the pass)
beside the every-step-minus-none difference, to show whether that counter holds all the
pass's cost.  ``--rings N`` first rebuilds the
funnel with N height bands (the same cone; the runs use 4), to see what smaller facet
boxes do to the candidates the pass walks.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import params as P  # this script's folder, yade_scripts/, is on sys.path
import quinoa as Q

VARIANTS = {"every_step": 1, "every_20": 20, "none": None, "visit_only": 1}
# --set edem: the study's rolling (EDEM's torque, rolling_model 2) every step and every 2nd step against
# the spring's pass every step and no pass: name -> (rolling_model, period or None for no pass).
EDEM_VARIANTS = {"none": (2, None), "spring_every_step": (0, 1), "edem_every_step": (2, 1), "edem_every_2": (2, 2)}


def visit_only(facet_ids: frozenset, cap: float) -> int:
    """The pass's reads without its writes: how many contacts it would have to look at closely."""
    n, it = 0, Q.O.iter
    for i in Q.O.interactions:  # real contacts only, tested as Model.fix_rolling tests them
        ph = i.phys
        if ph.normalForce.squaredNorm() > 0.0:
            if i.iterMadeReal != it:
                continue
            if ph.maxBendPl != cap and (i.id1 in facet_ids or i.id2 in facet_ids):
                n += 1
        elif ph.momentBend.squaredNorm() > 0.0:
            n += 1
    return n


def rebuild_funnel(O, facets: list, p: dict, rings: int) -> list:
    """Replace the funnel's facets (all but the chassis facet at z = 0) by ``rings`` bands in height."""
    chassis = [b for b in facets if abs(b.state.pos[2]) < 1e-12]
    for b in facets:
        if b not in chassis:
            O.bodies.erase(b.id)
    pla = [m.label for m in O.materials].index("pla")
    ids = Q.funnel_facets(p, pla, rings=rings)
    return chassis + [O.bodies[i] for i in ids]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoint", type=Path)
    ap.add_argument("params", type=Path, help="the run's params.json")
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--set", choices=["spring", "edem"], default="spring",
                    help="spring: the spring's pass every step / every 20 / none / visit only (the runs before "
                         "EDEM's torque); edem: EDEM's torque every step and every 2nd step, the spring's pass "
                         "every step, none (ratios to none)")
    ap.add_argument("--rings", type=int, default=None,
                    help="rebuild the funnel with this many height bands before timing (the runs use 4): "
                         "the same cone, smaller facet boxes")
    a = ap.parse_args(argv)
    if a.rings is not None and a.rings < 1:
        ap.error(f"--rings must be at least 1, got {a.rings}")
    echo = json.loads(a.params.read_text())["params"]
    # A checkpoint of an older model may echo settings that no longer exist: keep the known ones.
    raw = {k: v for k, v in echo.items() if k in P.SPECS or k == "profile"}
    O = Q.O
    O.load(str(a.checkpoint))
    from yade.wrapper import Facet

    facets = [b for b in O.bodies if isinstance(b.shape, Facet)]
    if a.rings is not None:
        facets = rebuild_funnel(O, facets, P.resolve(raw), a.rings)
    variants = {k: (0, v) for k, v in VARIANTS.items()} if a.set == "spring" else EDEM_VARIANTS
    times: dict[str, list[float]] = {k: [] for k in variants}
    cpu: dict[str, list[float]] = {k: [] for k in variants}
    timed_cpu: dict[str, list[float]] = {k: [] for k in variants}
    import __main__

    facet_ids = frozenset(f.id for f in facets)
    grains = sum(1 for b in O.bodies if b.isClump)
    contacts = sum(1 for f in facets for i in f.intrs() if i.isReal)
    for _ in range(a.repeats):
        for name, (rolling_model, period) in variants.items():
            model = Q.Model(P.resolve(raw | {"rolling_model": rolling_model, "rolling_fix_period": period or 1}),
                            existing=True)
            step = (lambda m=model: visit_only(facet_ids, m.cap_qp)) if name == "visit_only" \
                else (lambda m=model: m.fix_rolling(facet_ids))
            spent = [0.0]

            def timed(step=step, spent=spent) -> None:  # the pass's own CPU, as repose.py counts it
                c = time.process_time()
                step()
                spent[0] += time.process_time() - c

            __main__.bench_fix = timed
            O.engines = model.engines(fix_command="bench_fix()" if period else None)
            t0, c0 = time.perf_counter(), time.process_time()
            O.run(a.steps, True)
            times[name].append((time.perf_counter() - t0) / a.steps)
            cpu[name].append((time.process_time() - c0) / a.steps)
            timed_cpu[name].append(spent[0] / a.steps)
    # Every interaction the facets hold at the end, potential ones (bounding boxes only)
    # included: what Body.intrs() walks in C++ to return the real ones (a loaded checkpoint
    # holds only the real ones until the collider runs).
    from yade.utils import getBodyIdsContacts
    held = sum(len(getBodyIdsContacts(f.id)) for f in facets)
    real = sum(1 for f in facets for i in f.intrs() if i.isReal)
    med = {k: statistics.median(v) for k, v in times.items()}
    med_cpu = {k: statistics.median(v) for k, v in cpu.items()}
    if a.set == "edem":  # ratios within each repeat (the same load), then their median
        print(json.dumps({"grains": grains, "real_contacts_at_end": sum(1 for _ in O.interactions), "steps": a.steps,
                          "repeats": a.repeats, "median_cpu_s_per_step": med_cpu,
                          "median_cpu_ratio_to_none": {k: statistics.median(x / y for x, y in zip(v, cpu["none"]))
                                                       for k, v in cpu.items()},
                          "median_timed_pass_cpu_s_per_step": {k: statistics.median(v) for k, v in timed_cpu.items()},
                          "all_cpu_s_per_step": cpu}))
        return 0
    print(json.dumps({"grains": grains, "rings": a.rings, "facets": len(facets), "facet_contacts_at_start": contacts,
                      "facet_contacts_at_end": real, "facet_interactions_at_end": held, "steps": a.steps,
                      "repeats": a.repeats, "median_s_per_step": med,
                      "ratio_to_none": {k: med[k] / med["none"] for k in med},
                      "ratio_to_every_20": {k: med[k] / med["every_20"] for k in med},
                      "median_cpu_s_per_step": med_cpu,
                      "cpu_ratio_to_every_20": {k: med_cpu[k] / med_cpu["every_20"] for k in med_cpu},
                      "cpu_ratio_to_none": {k: med_cpu[k] / med_cpu["none"] for k in med_cpu},
                      # The in-run counter (result.json's rolling_fix_cpu_s) against the A/B difference:
                      "median_timed_pass_cpu_s_per_step": {k: statistics.median(v) for k, v in timed_cpu.items()},
                      "ab_pass_cpu_s_per_step": med_cpu["every_step"] - med_cpu["none"],
                      "all_s_per_step": times, "all_cpu_s_per_step": cpu}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
