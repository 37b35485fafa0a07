"""The analysis half of the quinoa DEM calibration study (never imports yade).

Layers, each importing only those above it in this list (``tests/test_layers.py``):

base      ``paths`` (every path, from the repository root), ``errors`` (``InputError``:
          bad input, exit 2), ``tables`` (reading and checking CSV tables), ``measured``
          (``doe_tables/measured.csv``), ``reference`` (``doe_tables/reference.csv``: the
          paper's reported results), ``fileio`` (the atomic write), ``provenance``
          (the commit behind a file) and ``contract`` (the one bridge to
          ``yade_scripts/params.py``: factors, settings, same_run, result keys, measured
          and reference values)
``stats``   pure statistics: designs, screening, rsm, verification, gp, discrepancy
``figures`` the plots
``study``   what runs simulations or writes ``results/``: the driver (the one runner),
            the stages, calibration, model error, the extension, the fidelity studies
``report``  ``results/report.md``, one module per section
``cli``     ``python -m analysis COMMAND``: the only module that parses options
"""
