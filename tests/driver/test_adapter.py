"""The adapter side of the driver template, without ROS or processes.

* :class:`SimAdapter` through the in-process loop (read, step, write: the rig advances in
  ``write()``) reproduces ``simulate()`` exactly, and its ground truth is the row of the
  sample last read, also after ``write()`` moved the rig on;
* the factory turns every bad ``driver.adapter`` into one ConfigError naming it;
* the guarded port refuses impossible samples (naming the value) and clamps every write;
* the template's base class refuses to run unimplemented and keeps the enable state;
* the trajectory CSV rebuilt from ground truth has the plant's rows.
"""

from __future__ import annotations

import dataclasses as dc
import math
import sys

import pytest
from hpa_core.control_loop import ControlLoop
from hpa_core.hardware import DeviceLimits, InputLimits
from hpa_core.params import ConfigError
from hpa_core.plant import STATE_NAMES
from hpa_core.port_loop import PortLoop
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate
from hpa_driver.adapter import Adapter, AdapterContext
from hpa_driver.factory import make_adapter
from hpa_driver.guard import GuardedPort, InputFaultError
from hpa_driver.schema import DriverParams
from hpa_driver.sim_adapter import SimAdapter
from hpa_driver.trajectory import TruthTrajectory

RUN = load_run("amplify_sine")


def context(run=RUN, **settings) -> AdapterContext:
    return AdapterContext(run.rig, run.loop, DriverParams(**settings),
                          DeviceLimits.from_rig(run.rig), None, scenario=run.scenario)


def test_sim_adapter_in_the_port_loop_equals_simulate():
    n = 200
    ref = simulate(RUN.rig, RUN.scenario, RUN.loop, make_controller(RUN), make_guidance(RUN),
                   duration=n / RUN.loop.rate)
    sim = SimAdapter(context())
    port = GuardedPort(sim, InputLimits.from_rig(RUN.rig))
    port.open()
    port.enable()
    loop = PortLoop(port, ControlLoop(make_controller(RUN), make_guidance(RUN)), 1e-3)
    for k in range(n):
        step = loop.tick()
        names, values = port.truth_row()  # after write(): still the row of sample k
        row = dict(zip(names, values, strict=True))
        for name in STATE_NAMES:
            assert row[name] == ref[name][k], (k, name)
        assert step.Q == (ref["Q_theta_cmd"][k], ref["Q_x_cmd"][k]), k
        if k:  # applied over the period that ended at t_k: the previous command
            assert row["Q_theta_applied"] == ref["Q_theta_cmd"][k - 1], k
    assert sim.rig.k == n and port.samples_read == n and port.samples_rejected == 0


def test_sim_adapter_truth_is_of_the_sample_last_read():
    sim = SimAdapter(context())
    assert sim.truth_row() is None  # nothing read yet
    sim.open()
    sim.enable()
    sim.read()
    before = sim.truth_row()
    sim.write(1e-6, 0.0)  # the rig advances one period
    assert sim.rig.k == 1
    assert sim.truth_row() == before
    sim.read()
    after = dict(zip(*sim.truth_row(), strict=True))
    assert after["Q_theta_applied"] == 1e-6 and after["theta"] != dict(zip(*before, strict=True))["theta"]
    sim.disable()
    assert sim.rig.command == (0.0, 0.0) and not sim.enabled
    sim.write(1e-6, 0.0)  # not applied while disabled
    assert sim.rig.command == (0.0, 0.0) and sim.counters["writes while disabled"] == 1


@pytest.mark.parametrize(("spec", "words"), [
    ("nocolon", "is not an adapter: use sim, udp or package.module:Class"),
    ("no_such_package.module:Thing", "could not import no_such_package.module"),
    ("hpa_driver.sim_adapter:Missing", "module hpa_driver.sim_adapter has no Missing"),
    ("tests.driver.lab_adapters:NotAnAdapter", "is not a hardware port"),
    ("bad name:X", "is not an adapter"),
])
def test_bad_adapter_names_fail_with_driver_adapter(spec, words):
    with pytest.raises(ConfigError) as e:
        make_adapter(spec, context())
    assert e.value.name == "driver.adapter" and words in str(e.value), str(e.value)
    assert "\n" not in str(e.value)


def test_udp_adapter_missing_is_one_clear_line(monkeypatch):
    # a workspace without hpa_udp: importing its adapter fails (None in sys.modules)
    monkeypatch.setitem(sys.modules, "hpa_udp.adapter", None)
    with pytest.raises(ConfigError) as e:
        make_adapter("udp", context())
    assert "could not import the udp adapter (hpa_udp.adapter)" in str(e.value)


def test_sim_and_lab_adapters_by_name():
    assert type(make_adapter("sim", context())) is SimAdapter
    lab = make_adapter("tests.driver.lab_adapters:GlitchAdapter", context())
    assert isinstance(lab, SimAdapter) and type(lab).__name__ == "GlitchAdapter"


def test_guarded_port_refuses_impossible_samples_and_clamps_writes():
    sim = SimAdapter(context())
    port = GuardedPort(sim, InputLimits.from_rig(RUN.rig))
    port.open()
    port.enable()
    m = port.read()
    bad = dc.replace(m, q=(m.q[0], math.nan))
    assert port.problem(bad).startswith("non-finite value in x=nan")
    far = dc.replace(m, q=(3.0, m.q[1]))
    assert port.problem(far) == "pitch position 3 rad"
    hot = dc.replace(m, pressures=(1e9, *m.pressures[1:]))
    assert port.problem(hot).startswith("pressure 1e+09 Pa")
    sim.read = lambda: far  # a broken encoder
    with pytest.raises(InputFaultError, match="pitch position 3 rad"):
        port.read()
    assert port.samples_rejected == 1 and port.last_problem == "pitch position 3 rad"
    lim = port.limits
    port.write(10 * lim.Q_theta_max, math.nan)
    assert sim.rig.command == (lim.Q_theta_max, 0.0) and port.writes_clamped == 1
    port.write(0.5 * lim.Q_theta_max, 0.0)
    assert port.writes_clamped == 1
    assert port.has_truth and port.has_wait


def test_the_template_base_class():
    class Half(Adapter):
        """A lab's first draft: only open()."""

        def open(self):
            self.opened = True

    a = Half(context())
    assert a.limits == DeviceLimits.from_rig(RUN.rig)
    a.open()
    with pytest.raises(NotImplementedError, match=r"Half.read\(\) is not implemented"):
        a.read()
    with pytest.raises(NotImplementedError, match=r"Half.write\(\)"):
        a.write(0.0, 0.0)
    a.enable()
    assert a.enabled
    a.close()  # close() disables: zero flow first
    assert not a.enabled
    assert a.wait(1.0) is True and a.truth_row() is None and a.counters == {}
    port = GuardedPort(a, InputLimits.from_rig(RUN.rig))
    assert not port.has_truth  # the template's None is no ground truth


def test_trajectory_from_ground_truth_has_the_plants_rows(tmp_path):
    sim = SimAdapter(context())
    sim.open()
    sim.enable()
    out = TruthTrajectory(str(tmp_path / "t.csv"), 1e-3)
    written = []
    for k in range(3):
        sim.read()
        out.sample(k, *sim.truth_row())
        state = list(sim.rig.state)
        Q = (1e-6 * (k + 1), -2e-6)
        sim.write(*Q)
        written.append((k, state, Q))
    sim.read()
    final = list(sim.rig.state)
    out.end(3, *sim.truth_row())
    out.close()
    lines = (tmp_path / "t.csv").read_text().splitlines()
    assert lines[0] == ",".join(("k", "t", *STATE_NAMES, "Q_theta_cmd", "Q_x_cmd"))
    for (k, state, Q), line in zip(written, lines[1:4], strict=True):
        assert line == ",".join(map(repr, (k, k * 1e-3, *state, *Q)))
    assert lines[4] == ",".join(map(repr, (3, 3e-3, *final))) + ",,"


def test_udp_adapter_gets_its_own_section_through_the_generic_path():
    """No special case: udp is made by from_context from its driver.udp.* values."""
    from hpa_driver.factory import adapter_class, settings_section
    from hpa_udp.adapter import UdpAdapter
    from hpa_udp.settings import UdpSettings

    cls = adapter_class("udp")
    sec = settings_section("udp", cls)
    assert cls is UdpAdapter and sec.key == "driver.udp" and sec.cls is UdpSettings
    assert [s.name for s in sec.specs()] == ["driver.udp.host", "driver.udp.port",
                                             "driver.udp.local_port"]
    own = {"host": "10.0.0.7", "port": 47999, "local_port": 47001}
    ctx = dc.replace(context(open_timeout=0.3), params=own)
    a = make_adapter("udp", ctx, cls)
    assert (a.host, a.port, a.local_port, a.open_timeout) == ("10.0.0.7", 47999, 47001, 0.3)
    assert a.limits == ctx.limits and not a.enabled
    # the sim adapter has no section of its own
    assert settings_section("sim", adapter_class("sim")) is None


def test_an_unregistered_settings_section_is_one_clear_line():
    class Orphan(SimAdapter):
        SETTINGS = "driver.nowhere"

    from hpa_driver.factory import settings_section

    with pytest.raises(ConfigError) as e:
        settings_section("lab:Orphan", Orphan)
    assert e.value.name == "driver.adapter" and "'driver.nowhere' is not registered" in str(e.value)
