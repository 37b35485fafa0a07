"""Everything that runs simulations or writes ``results/``.

``config``       the configuration of every command and stage: frozen, typed dataclasses
                 that :mod:`analysis.cli` builds from the options (the study never parses options)
``driver``       the one runner every simulation goes through: a design table's rows
                 (``run_design``, resumable, locked, time-limited, killed with the driver)
                 and the YADE scripts that are not rows (``run_script``, ``map_runs``)
``stages``       the study's chain: pb, steepest, bbd, verify (each reads only earlier stages)
``chain``        a stage as a command, and the chain of them with the report (``run_all.sh``)
``commands``     the commands on a given table: design, screen, rsm, verify, figures, discrepancy
``calibrate``    the sequential calibration (Gaussian-process surrogate, consistent set)
``model_error``  the model-error study: runs at the measured inputs, before and after the extension
``extension``    the extended model's inputs from the virtual bench tests
``fidelity``     the fidelity studies of the ``fast`` profile (``benchmarks/fidelity.py`` runs them)
"""
