"""Pure statistics of the study: DataFrames or arrays in, documented result objects out.

No module here parses a command line, starts a process or writes a file (enforced by
``tests/test_layers.py``), nor reads one: the files and the text around these numerics are
the study's (for example :mod:`analysis.study.discrepancy_io`). Each module lists its public
surface in ``__all__``.

``designs``       the design tables (Plackett-Burman, steepest ascent, Box-Behnken, repeats)
``screening``     Plackett-Burman effects, contributions, t-tests and Lenth's method
``rsm``           quadratic response surface, Design-Expert ANOVA, reduction, solving for a target
``verification``  relative errors and t-test of repeated runs against a measured value
``gp``            the Gaussian-process surrogate of the sequential calibration
``sequential``    its numerics: initial design, candidates, the chosen point, the consistent set
``discrepancy``   the statistics of the model-error study (causes, extension, leave-one-out gain)
``joining``       checking and joining its measured and simulated tables
``rest``          the rest threshold replayed on a run's settling trace, and its choice
"""
