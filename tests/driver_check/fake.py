"""A synthetic checker run (no ROS): the records an ideal or a faulty driver would produce.

The timeline follows :mod:`hpa_driver_check.runner` (baseline, four direction moves,
watchdog, second publisher, lifecycle). The arm moves at the commanded speed (first-order
lag of 15 ms, like the transformer) while the driver applies the command; the sensors add
seeded noise. Each keyword turns on one fault.
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from hpa_core.actuators import Actuators
from hpa_driver_check.expect import Expectation
from hpa_driver_check.records import (
    DiagRec,
    Endpoint,
    Gathered,
    JointRec,
    Move,
    PressureRec,
    Transition,
    WrenchRec,
)
from hpa_driver_check.tolerances import Tolerances

JS = "sensor_msgs/msg/JointState"


@dataclass
class Faults:
    rate: float = 1000.0          # publish rate [Hz]
    stall: float = 0.0            # one stall of this many seconds in the baseline
    jitter: float = 0.0           # 10 % of the ticks this late [s] (then catching up)
    gap_every: int = 0            # every n-th period is `gap` longer (a loop that blocks)
    gap: float = 0.0
    pitch_sign: int = 1           # -1: the pitch flow applied with the wrong sign
    watchdog: bool = True         # False: the last command is held for ever
    single_source: bool = True    # False: a second publisher changes nothing
    names: bool = True            # False: joint_states names wrong
    pressure_scale: float = 1.0   # 1e-5: pressures in bar
    frame: str = "hpa_base"
    age: float = 0.0003           # delivery delay [s]
    clock_offset: float = 0.0     # stamps offset from the checker's clock [s]
    lifecycle: bool = True        # False: cleanup does not reach unconfigured
    inactive_moves: bool = False  # True: the commands are applied while inactive
    drift: float = 0.0            # pitch speed under zero flow while active [rad/s]
    backwards_every: int = 0      # every n-th stamp goes back by one period
    nan_every: int = 0            # every n-th joint_states has a NaN
    dies: bool = False            # publishes nothing after the watchdog phase


def run(exp: Expectation, tol: Tolerances, f: Faults | None = None, seed: int = 1) -> Gathered:
    f = f or Faults()
    rnd = random.Random(seed)
    act = Actuators.from_config(exp.rig.cylinder, exp.rig.motor, exp.rig.arm)
    g = Gathered(driver="/hpa/plant", diag_prefix="hpa_plant:", command_timeout=0.05,
                 command_timeout_from="the driver's plant.command_timeout")
    g.driver_params = {"plant.command_timeout": 0.05, "plant.command_source": "/hpa/controller"}
    g.publishers = {t: [Endpoint("/hpa/plant", typ, True)] for t, typ in
                    (("joint_states", JS), ("pressures", JS),
                     ("handle_wrench", "geometry_msgs/msg/WrenchStamped"))}
    g.command_subscribers = [Endpoint("/hpa/plant", JS, True)]
    state = {"q": [0.0, 0.65], "v": [0.0, 0.0], "t": 0.0, "k": 0, "cmd": (0.0, 0.0),
             "last_cmd": 0.0, "answering": True, "active": True, "safe": False,
             "publishing": True}
    dt = 1.0 / f.rate
    speeds = (tol.test_speed_theta, tol.test_speed_x)

    def step(seconds: float, flow: tuple[float, float] = (0.0, 0.0), timer: bool = False
             ) -> None:
        """Advance the fake driver by ``seconds`` with the checker commanding ``flow``
        (answering each sample, or on a timer while the driver publishes nothing)."""
        end = state["t"] + seconds
        while state["t"] < end:
            t = state["t"]
            if (state["answering"] and state["active"]) or timer:
                state["cmd"], state["last_cmd"] = flow, t
            fresh = (not f.watchdog) or t - state["last_cmd"] <= g.command_timeout
            applied = state["cmd"] if fresh and (state["active"] or f.inactive_moves) else (0, 0)
            if state["safe"] and f.single_source:
                applied = (0.0, 0.0)
            target = [applied[0] / flows_per_speed[0] * f.pitch_sign,
                      applied[1] / flows_per_speed[1]]
            for i in (0, 1):
                state["v"][i] += (target[i] - state["v"][i]) * min(1.0, dt / 0.015)
                state["q"][i] += state["v"][i] * dt
            if state["active"]:
                state["q"][0] += f.drift * dt  # a valve offset: only while enabled
            state["t"] += dt
            state["k"] += 1
            if state["active"] and state["publishing"]:
                emit(state["t"])
            if f.stall and abs(state["t"] - 1.0) < dt / 2:
                state["t"] += f.stall
            if f.gap_every and state["k"] % f.gap_every == 0:
                state["t"] += f.gap

    q0 = (0.0, 0.65)
    flows = exp.flow_for_speed(q0, speeds)
    flows_per_speed = (flows[0] / speeds[0], flows[1] / speeds[1])

    def emit(t: float) -> None:
        k = state["k"]
        # a late tick (10 % of them, by f.jitter), then the timer catches up back to back
        late = f.jitter if f.jitter and rnd.random() < 0.1 else 0.0
        stamp = max(t + f.clock_offset + late, state.get("last_stamp", -1.0) + 2e-5)
        state["last_stamp"] = stamp
        if f.backwards_every and k % f.backwards_every == 0:
            stamp -= 2 * dt
        ns = int(stamp * 1e9)
        recv, age = t + f.age, f.age - f.clock_offset
        q = (state["q"][0] + rnd.gauss(0, 1e-4), state["q"][1] + rnd.gauss(0, 1e-5))
        qd = (state["v"][0] + rnd.gauss(0, 2e-3), state["v"][1] + rnd.gauss(0, 5e-4))
        G = exp.gravity(q)[0]
        P_th = act.cylinder.pressure_for_torque(G, q[0])
        P = tuple(p * f.pressure_scale for p in (P_th, exp.rig.cylinder.P_T, 3.65e6, 3.65e6))
        F_a = exp.actuator_force(q, (P_th, exp.rig.cylinder.P_T, 3.65e6, 3.65e6))
        if not f.names:
            g.joints.append(JointRec(recv, age, ns, f.frame, "names", names=("theta", "x")))
        elif f.nan_every and k % f.nan_every == 0:
            g.joints.append(JointRec(recv, age, ns, f.frame, "non_finite"))
        else:
            g.joints.append(JointRec(recv, age, ns, f.frame, None, q, qd, F_a))
        g.pressures.append(PressureRec(recv, age, ns, None, P))
        g.wrenches.append(WrenchRec(recv, age, ns, f.frame, None, (0.0, 0.0)))

    def move(joints, sign, seconds, phase):
        flow = [0.0, 0.0]
        for j in joints:
            flow[j] = sign * flows[j]
        t0 = state["t"] + f.age
        step(seconds, (flow[0], flow[1]))
        for j in joints:
            g.moves.append(Move(j, sign, sign * flows[j], sign * speeds[j], t0,
                                state["t"] + f.age, "", phase))

    # baseline
    step(0.3)
    t0 = state["t"]
    step(tol.baseline_time)
    g.phases["baseline"] = (t0 + f.age, state["t"] + f.age)
    # direction
    t0 = state["t"]
    for j in (0, 1):
        for s in (1, -1):
            move([j], s, tol.move_time, "direction")
            step(tol.settle_time)
    g.phases["direction"] = (t0, state["t"] + f.age)
    # watchdog
    t0 = state["t"]
    move([0, 1], 1, tol.move_time, "watchdog")
    g.watchdog_last_command = state["last_cmd"] + 1e-4
    state["answering"] = False
    step(g.command_timeout + tol.watchdog_margin + 0.4)
    state["answering"] = True
    step(tol.settle_time)
    g.phases["watchdog"] = (t0, state["t"] + f.age)
    state["publishing"] = not f.dies
    # second publisher
    t0 = state["t"]
    flow = (-flows[0], 0.0)
    step(0.3, flow)
    g.intruder_created = state["t"]
    step(0.1, flow)
    state["safe"] = True
    step(0.4, flow)
    if f.single_source:
        g.diagnostics.append(DiagRec(state["t"], "hpa_plant: loop", 2, "second flow_command"))
    step(0.5, flow)
    state["safe"] = False
    g.moves.append(Move(0, -1, -flows[0], -speeds[0], t0, state["t"], "", "source"))
    step(tol.settle_time)
    g.phases["source"] = (t0, state["t"] + f.age)
    # lifecycle
    step(0.2)
    t_de = state["t"] + f.age
    g.transitions.append(Transition("deactivate", "inactive", "inactive"))
    state["active"], state["answering"] = False, False
    step(tol.inactive_time, (flows[0], flows[1]), timer=True)
    step(0.05)
    state["answering"] = True
    g.phases["inactive"] = (t_de, state["t"] + f.age)
    g.transitions.append(Transition("activate", "active", "active"))
    state["active"] = True
    t_re = state["t"] + f.age
    step(0.3)
    g.phases["reactivated"] = (t_re, state["t"] + f.age)
    for name, want in (("deactivate", "inactive"), ("cleanup", "unconfigured"),
                       ("configure", "inactive"), ("activate", "active")):
        reached = "inactive" if name == "cleanup" and not f.lifecycle else want
        g.transitions.append(Transition(name, want, reached))
        if reached != want:
            break
    return g
