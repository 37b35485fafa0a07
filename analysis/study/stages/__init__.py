"""The study's stages, in order: ``python -m analysis stage NAME [options]`` (parsed in :mod:`analysis.cli`).

``pb``        Plackett–Burman screening → significant factors
``steepest``  steepest ascent over them → best step
``bbd``       Box–Behnken around it → reduced quadratic model → calibrated point
``verify``    repeats at that point → errors, t-test
``report``    ``<results>/report.md`` from the stage files

Each stage reads only earlier stages' files under ``--results`` and can be run again:
the designs are regenerated identically and the driver skips finished runs. Every
automatic decision is printed with its reason and the flag that overrides it.
Exit status: 0 done, 1 runs failed (named), 2 bad input or an earlier stage missing.
``run_all.sh`` runs them all.
"""
