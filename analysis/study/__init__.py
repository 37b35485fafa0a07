"""Everything that runs simulations or writes ``results/``.

``driver``       the one runner every simulation goes through: a design table's rows
                 (``run_design``, resumable, locked, time-limited, killed with the driver)
                 and the YADE scripts that are not rows (``run_script``, ``map_runs``)
``stages``       the study's chain: pb, steepest, bbd, verify (each reads only earlier stages)
``calibrate``    the sequential calibration (Gaussian-process surrogate, consistent set)
``model_error``  the model-error study: runs at the measured inputs, before and after the extension
``extension``    the extended model's inputs from the virtual bench tests
``fidelity``     the fidelity studies of the ``fast`` profile (``benchmarks/fidelity.py`` runs them)
"""
from typing import Any

# The parsed options of a command, as analysis.cli hands them over (an argparse.Namespace:
# one attribute per option, named as the option). The study never parses options itself.
Options = Any
