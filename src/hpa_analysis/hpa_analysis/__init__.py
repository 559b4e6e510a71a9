"""HPA analysis of recorded bags (see ``docs/report.md``).

- :func:`hpa_analysis.columns.bag_columns`: a bag as time-aligned numpy columns named like
  ``hpa_core.simulator.SimResult.data``.
- :func:`hpa_analysis.runconfig.resolve`: the configuration of a recorded run.
- :mod:`hpa_analysis.report` (``hpa-report``): metrics, figures and ``report.md``.
- :mod:`hpa_analysis.replay` (``hpa-replay-check``): drive the controller from a bag and compare.
- :mod:`hpa_analysis.golden`: checking and trimming the golden bags of ``tests/golden``.
- :mod:`hpa_analysis.foxglove`: the Foxglove layout of ``config/foxglove``.

Bags are read with :mod:`hpa_bag` (storage only).
"""
