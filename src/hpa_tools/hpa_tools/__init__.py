"""The offline tools around the core: ``hpa-sim``, the figures, the progress bar, the core benchmark.

They live outside :mod:`hpa_core` so that the core stays a library of math (its package.xml
needs numpy, numba and PyYAML): :mod:`hpa_tools.sim_cli` (``hpa-sim``),
:mod:`hpa_tools.plots` (matplotlib figures of a run), :mod:`hpa_tools.progress` (tqdm bars on
stderr) and :mod:`hpa_tools.core_bench` (the compiled and Python step timings ``hpa-bench``
reports).
"""
