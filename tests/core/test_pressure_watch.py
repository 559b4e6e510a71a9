"""PressureWatch: chamber pressures against the supply and the relief setting (issue 22)."""

from __future__ import annotations

import math

from hpa_core.config import default_rig
from hpa_core.hardware import PressureWatch
from hpa_core.sensors import PRESSURE_NAMES


def test_counts_per_sample_and_window():
    w = PressureWatch(7e6, 10e6)
    assert w.peak == -math.inf and w.window() == (0, 0)
    w.check((1e6, 0.3e6, 3.5e6, 3.5e6))           # nothing
    w.check((7.0e6, 0.3e6, 3.5e6, 3.5e6))          # at the supply: not above
    assert (w.above_supply, w.above_relief) == (0, 0)
    w.check((0.3e6, 7.2e6, 3.5e6, 7.1e6))          # two channels above: one sample
    w.check((0.3e6, 0.3e6, 3.5e6, 10.5e6))         # above the relief (and the supply)
    assert (w.above_supply, w.above_relief) == (2, 1)
    assert w.peak == 10.5e6 and w.peak_channel == PRESSURE_NAMES[3]
    assert w.window() == (2, 1)
    assert w.window() == (0, 0)                    # a new window
    w.check((7.5e6, 0.0, 0.0, 0.0))
    assert w.window() == (1, 0) and (w.above_supply, w.above_relief) == (3, 1)


def test_from_rig_takes_supply_and_relief():
    rig = default_rig()
    w = PressureWatch.from_rig(rig)
    assert (w.P_supply, w.P_relief) == (rig.supply.P_s, rig.supply.P_relief)
    assert w.P_supply < w.P_relief
