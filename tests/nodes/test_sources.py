"""One source per input, in real time at 1 kHz: a foreign publisher on any input moves nothing.

The plant and the controller (and the guidance) run ``hold`` / ``guide_circle`` in real time;
the probe node (``/hpa/probe``) then publishes complete, in-range samples on one input topic
at 500 Hz, with a handle force 300 N above the real one. What must hold:

* no ``flow_command`` (``guidance_force``) answers a stamp the intruder published;
* the consumer reports ERROR on /diagnostics naming the topic and ``/hpa/probe`` (the time
  from the intruder's first message after the match until the probe has that ERROR is
  printed: a measurement, not a bound, on this shared machine);
* once the intruder's publisher is destroyed the consumer answers plant samples again (the
  time is printed);
* a foreign ``handle_wrench`` stream stamped 15 ms ahead (inside ``timing.future_tolerance``)
  trips the same named safe state rather than starving the loop.
"""

from __future__ import annotations

import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hpa_ros.convert import labelled, ns_to_time, time_to_ns
from hpa_ros.topics import PRESSURE_NAMES
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

ERROR = b"\x02"
RESULTS: list[dict] = []  # figures of the cases run (printed; docs/reliability.md)


def _msgs(ns: int, force: float = 300.0):
    stamp = ns_to_time(ns)
    js = JointState(name=["pitch", "reach"], position=[0.0, 0.65], velocity=[0.0, 0.0])
    js.header.stamp, js.header.frame_id = stamp, "hpa_base"
    pr = labelled(stamp, PRESSURE_NAMES, (1.0e6, 3.0e5, 3.5e6, 3.5e6))
    wr = WrenchStamped()
    wr.header.stamp, wr.header.frame_id = stamp, "hpa_base"
    wr.wrench.force.x = force
    ct = JointState(name=["V_L_0", "V_L_1"], position=[0.0, 0.0])
    ct.header.stamp = stamp
    gf = JointState(name=["pitch", "reach"], effort=[5.0, 50.0])
    gf.header.stamp = stamp
    return {"joint_states": js, "pressures": pr, "handle_wrench": wr,
            "controller_state": ct, "guidance_force": gf}


def _error_names(probe, status: str, topic: str, since: int) -> float | None:
    """Receive time [s, monotonic] of the first ERROR of ``status`` naming topic and probe."""
    for t, arr in probe.stamped["/diagnostics"]:
        if t < since:
            continue
        for st in arr.status:
            if (st.name == status and st.level == ERROR and topic in st.message
                    and "/hpa/probe" in st.message):
                return t
    return None


class _Stamped:
    """Receive times of the probe's messages (monotonic ns), per topic."""

    def __init__(self, probe):
        self.probe = probe
        probe.stamped = {}

    def subscribe(self, topic, msg_type):
        from hpa_ros.topics import DATA_QOS

        rows = self.probe.stamped.setdefault(topic, [])

        def cb(m):
            rows.append((time.monotonic_ns(), m))

        self.probe._keep.append(self.probe.node.create_subscription(msg_type, topic, cb,
                                                                     DATA_QOS))


def _start(procs, scenario: str, guidance: bool):
    extra = ("loop.duration:=1000.0", "timing.diagnostics_period:=0.2")
    names = ["controller", *(["guidance"] if guidance else []), "plant"]
    started = {n: procs.start(n, [exe(f"hpa-{n}"), *ros_args(scenario, *extra)])
               for n in names}
    for n, p in started.items():
        assert p.wait_line(f"hpa-{n}: ready", 180), n
    return started


CASES = [  # (scenario, topic, consumer, answer topic)
    ("hold", "joint_states", "controller", "flow_command"),
    ("hold", "handle_wrench", "controller", "flow_command"),
    ("guide_circle", "guidance_force", "controller", "flow_command"),
    ("guide_circle", "controller_state", "guidance", "guidance_force"),
]


@pytest.mark.parametrize("scenario, topic, consumer, answer", CASES,
                         ids=[f"{c[1]}->{c[2]}" for c in CASES])
@pytest.mark.parametrize("skew_ms", [0.0, 15.0], ids=["same-clock", "skewed-15ms"])
def test_a_foreign_publisher_moves_nothing(procs, probe, scenario, topic, consumer, answer,
                                           skew_ms):
    if skew_ms and topic not in ("handle_wrench",):
        pytest.skip("the skewed stream is the handle_wrench case of the issue")
    nodes = _start(procs, scenario, scenario.startswith("guide"))
    rec = _Stamped(probe)
    rec.subscribe(answer, JointState)
    rec.subscribe("/diagnostics", DiagnosticArray)
    status = f"hpa_{consumer}: loop"
    assert probe.spin_until(lambda: len(probe.stamped[answer]) > 200, 30), "no answers"
    msg_type = WrenchStamped if topic == "handle_wrench" else JointState
    pub = probe.publisher(topic, msg_type)
    # the first message that can arrive is the first one after the consumer matched it
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0, 10)
    sent: set[int] = set()
    t_first = None
    end = time.monotonic() + 1.0
    while time.monotonic() < end:  # 500 Hz for 1 s
        ns = probe.node.get_clock().now().nanoseconds + int(skew_ms * 1e6)
        pub.publish(_msgs(ns)[topic])
        sent.add(ns)
        if t_first is None:
            t_first = time.monotonic_ns()
        probe.spin(0.002)
    t_err = _error_names(probe, status, topic, t_first)
    assert t_err is not None, [s.message for _, a in probe.stamped["/diagnostics"][-5:]
                               for s in a.status if s.name == status]
    detect_ms = (t_err - t_first) * 1e-6
    answered = {time_to_ns(m.header.stamp) for _, m in probe.stamped[answer]}
    assert not sent & answered, f"{len(sent & answered)} intruder samples answered"
    # the intruder leaves: answers to the source's samples come back within 1 s
    probe.node.destroy_publisher(pub)
    probe._keep.remove(pub)
    t_leave = time.monotonic_ns()

    def answer_of_source(t, m):
        return (t > t_leave and time_to_ns(m.header.stamp) not in sent
                and any(v != 0.0 for v in (*m.position, *m.effort)))

    def resumed():
        return any(answer_of_source(t, m) for t, m in probe.stamped[answer][-50:])

    assert probe.spin_until(resumed, 5.0), "no answer after the intruder left"
    t_back = next(t for t, m in probe.stamped[answer] if answer_of_source(t, m))
    resume_ms = (t_back - t_leave) * 1e-6
    print(f"\n{topic}->{consumer} skew {skew_ms} ms: ERROR after {detect_ms:.1f} ms, "
          f"answers again after {resume_ms:.1f} ms")
    # wall-clock figures are measurements (docs/reliability.md), not pass/fail: the safety
    # property is that no intruder sample was answered at all (above)
    RESULTS.append({"topic": topic, "consumer": consumer, "skew_ms": skew_ms,
                    "sent": len(sent), "answered_intruder": len(sent & answered),
                    "error_ms": round(detect_ms, 1), "resume_ms": round(resume_ms, 1)})
    for n in reversed(list(nodes)):
        assert nodes[n].stop() == 0, n
