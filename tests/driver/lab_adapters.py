"""Adapters a lab could write, for the tests: loaded by name (``driver.adapter:=...``).

* :class:`GlitchAdapter`: the simulated rig, but the first read of one sample returns a NaN
  reach position (a broken encoder): the template must not publish it and must go to the
  safe state;
* :class:`NotAnAdapter`: lacks the port's methods;
* :class:`StopsAdapter` / :class:`EndsAdapter`: a rig that falls silent, without / with
  saying that its run ended (``done``);
* :class:`EveryOtherAdapter`: a rig with its own clock that has a new sample at every other
  ``wait()`` (a rig ticking in another phase than the driver), counting the writes;
* :class:`FixedRigAdapter`: the simulated rig without the simulator's capabilities, as real
  hardware is (its time is its own, no true pose, no runtime physics, no extra status).
"""

from __future__ import annotations

import dataclasses as dc

from hpa_core.hardware import Adapter
from hpa_driver.sim_adapter import SimAdapter

#: the sample GlitchAdapter corrupts (once)
GLITCH_SAMPLE = 20


class GlitchAdapter(SimAdapter):
    """SimAdapter whose first read of sample GLITCH_SAMPLE has x = NaN.

    A broken encoder on real hardware: not paced by its writes (a real rig's fault latches
    until deactivate and activate; a simulator's fault ends its run).
    """

    PACED_BY_WRITES = False

    def __init__(self, context):
        super().__init__(context)
        self.glitched = False

    def read(self):
        m = super().read()
        if self.rig.k == GLITCH_SAMPLE and not self.glitched:
            self.glitched = True
            return dc.replace(m, q=(m.q[0], float("nan")))
        return m


class NotAnAdapter:
    """Has no read/write: the factory must refuse it."""

    def __init__(self, context):
        self.context = context


#: the sample after which StopsAdapter / EndsAdapter send nothing new
STOP_SAMPLE = 30


class StopsAdapter(SimAdapter):
    """A rig that falls silent after STOP_SAMPLE samples (wait() is False from then on)."""

    PACED_BY_WRITES = False  # a rig whose time is its own (real hardware)

    ends = False

    def wait(self, timeout):
        return self.rig.k < STOP_SAMPLE

    @property
    def done(self):
        return self.ends and self.rig.k >= STOP_SAMPLE


class EndsAdapter(StopsAdapter):
    """The same, but it says its run ended (a simulated rig with its own clock)."""

    ends = True


class EveryOtherAdapter(SimAdapter):
    """Its own clock: a write only sets the command; every other wait() is a new period.

    The rig integrates one period (with the command written last) when wait() says a new
    sample is there, i.e. at every second call; :attr:`counters` counts the writes.
    """

    PACED_BY_WRITES = False  # a rig whose time is its own (real hardware)

    def __init__(self, context):
        super().__init__(context)
        self.calls = self.writes = 0

    def write(self, Q_theta, Q_x):
        self.writes += 1
        self.rig.write(Q_theta, Q_x)  # held until the rig's next period

    def wait(self, timeout):
        self.calls += 1
        if self.calls % 2:
            return False
        self.rig.advance()
        return True

    @property
    def counters(self):
        return {**super().counters, "writes": self.writes}


class FixedRigAdapter(SimAdapter):
    """The simulated rig behind the defaults of a real rig's capabilities (hpa_core.hardware)."""

    PACED_BY_WRITES = False
    marker_pose = Adapter.marker_pose
    rebuild = Adapter.rebuild
    status = Adapter.status
