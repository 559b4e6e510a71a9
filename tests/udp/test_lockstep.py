"""Lock-step through UDP equals simulate() bit for bit, with and without a faulty network.

The host side is hpa_udp.host.run_host: a hpa_core.port_loop.PortLoop on the UdpAdapter with
the scenario's ControlLoop (controller and guidance from hpa_core.setup_run, as simulate()
gets them); the rig side a RigServer (the SimulatedRig of simulate()) in a thread.
"""

from __future__ import annotations

import math
import struct

import pytest
from hpa_core.plant import STATE_NAMES
from hpa_core.simulator import simulate
from hpa_udp.host import bit_differences, run_host
from hpa_udp.protocol import NO_SAMPLE, Kind

from .conftest import adapter_for, loop_for, quiesce, serving
from .faults import FaultySocket


def bits(xs):
    return [struct.pack("<d", x) for x in xs]


def through_udp(run, *, wrap_rig=None, wrap_host=None):
    with serving(run, "lockstep", wrap=wrap_rig) as server:
        adapter = adapter_for(server, run, wrap_socket=wrap_host)
        adapter.open()
        rec = run_host(adapter, loop_for(run), 1.0 / run.loop.rate,
                       sample_timeout=10.0)
        server.stop_thread()
        quiesce(server, adapter)
        counters = adapter.counters
        rig_counters = server.counters
        for w in (wrap_rig, wrap_host):  # what was injected up to now (not the goodbyes)
            if w is not None:
                w.freeze()
        adapter.close()
    return rec, counters, rig_counters


def assert_equal_to_simulate(run, rec):
    sim = simulate(run.rig, run.scenario, run.loop, loop_for(run).controller, loop_for(run).guidance)
    n = len(sim.t)
    assert rec.k == list(range(n))
    assert len(sim.data) > 40  # states, truth, measurements, commands, controller state
    assert bit_differences(rec.data, sim.data) == {}
    assert bits(rec.final_truth[:len(STATE_NAMES)]) == bits(sim.meta["final_state"])
    # the comparison can fail: one changed bit is found
    rec.data["theta"][n // 2] = math.nextafter(rec.data["theta"][n // 2], math.inf)
    assert set(bit_differences(rec.data, sim.data)) == {"theta"}
    return sim


@pytest.mark.parametrize(("scenario", "duration"), [("guide_circle", 0.3),
                                                     ("amplify_sine", 0.25)])
def test_lockstep_through_udp_equals_simulate_bit_for_bit(short_run, scenario, duration):
    run = short_run(scenario, duration)
    rec, c, rig_c = through_udp(run)
    sim = assert_equal_to_simulate(run, rec)
    if scenario == "guide_circle":
        assert any(k.startswith("guide_") for k in sim.data)  # guidance really ran
    # nothing was lost on localhost: no repair was needed
    for key in ("lost", "late", "duplicate", "corrupt", "foreign", "overwritten"):
        assert c[key] == 0, (key, c)
    assert rig_c["lost"] == rig_c["corrupt"] == rig_c["unanswered"] == 0, rig_c


def answers(kind, flags, seq, data):
    """A command answering a sample (not an enable/disable state change)."""
    return struct.unpack_from("<Q", data, 20)[0] != NO_SAMPLE


RATES = {"drop": 0.03, "duplicate": 0.03, "reorder": 0.03, "corrupt": 0.03}


def test_lockstep_recovers_every_fault_exactly(short_run):
    """Drops, duplicates, reorders and corruption both ways: still simulate(), bit for bit."""
    run = short_run("guide_circle", 0.25)
    to_host, to_rig = {}, {}

    class Wrap:
        def __init__(self, seed, into):
            self.seed, self.into = seed, into

        def __call__(self, sock):
            self.into["w"] = FaultySocket(sock, seed=self.seed, rates=RATES)
            return self.into["w"]

        def freeze(self):
            self.into["w"].freeze()

    wrap_rig, wrap_host = Wrap(1, to_host), Wrap(2, to_rig)

    rec, c, rig_c = through_udp(run, wrap_rig=wrap_rig, wrap_host=wrap_host)
    assert_equal_to_simulate(run, rec)
    h, r = to_host["w"], to_rig["w"]
    got_h, got_r = h.counts(), r.counts()
    print("injected rig->host", dict(got_h), "host->rig", dict(got_r))
    print("adapter", c)
    print("rig", rig_c)
    for f in ("drop", "duplicate", "reorder", "corrupt"):  # the seeds inject every class
        assert got_h[f] >= 3 and got_r[f] >= 3, (f, got_h, got_r)
    # corruption: every corrupted datagram is counted by its receiver, none taken
    assert c["corrupt"] == got_h["corrupt"] == c["corrupt_crc"]
    assert rig_c["corrupt"] == got_r["corrupt"]
    # repeats: each injected duplicate is dropped (and counted) by the receiver
    assert c["duplicate"] + c["resent"] + c["late"] >= got_h["duplicate"]
    assert rig_c["duplicate"] + rig_c["late"] >= got_r["duplicate"]
    # losses: each lost sample or lost answer (dropped, corrupted, held back) stalls the rig
    # until it re-sends the sample; the adapter then re-sends its answer. A held-back datagram
    # is released by the next one sent even when that one is lost: one stall for both.
    stalls = (sum(n for f, n in h.counts(Kind.SAMPLE, lambda k, fl, s, d: not fl & 4).items()
                  if f != "duplicate")
              + sum(n for f, n in r.counts(Kind.COMMAND, answers).items() if f != "duplicate")
              - sum(f in ("drop", "corrupt") for w in (h, r) for *_, f in w.released))
    assert rig_c["resent"] >= stalls > 10
    assert c["command_resends"] >= 1
    assert c["overwritten"] == 0  # lock-step: every sample was read
