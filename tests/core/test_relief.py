"""The simulated plant's relief valve: no chamber pressure beyond what the circuit allows.

Every chamber has a relief valve to tank, Q = k_r max(0, P − P_relief) (devices.relief_flow,
supply.* in config/rig.yaml). The pitch cap chamber is fed by the transformer, a flow source
of at most Q_max; stalled against a hard stop, its pressure settles at P_relief + Q_max/k_r.
The motor sides are fed from the supply P_s < P_relief through the valve. Property: for any
flow commands (beyond the device limits too) and any constant external push on the arm, no
chamber pressure exceeds P_relief + (Q_max + the flow the arm's motion displaces) / k_r, and
without the relief valve the same run goes far beyond it.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
from hpa_core.config import (
    EnvironmentParams,
    InitialParams,
    OperatorParams,
    ProfileParams,
    ScenarioConfig,
)
from hpa_core.plant import Plant, PlantModel
from hypothesis import given, settings
from hypothesis import strategies as st


def _run(rig, Qth, Qx, push, T=0.6):
    sc = ScenarioConfig(initial=InitialParams(theta=0.5, x=0.85),
                        operator=OperatorParams(model="none"),
                        environment=EnvironmentParams(external=ProfileParams(
                            kind="constant", frame="joint", offset=push)))
    m = PlantModel.build(rig, sc)
    p = Plant(m, m.initial_state(sc.initial), 2.5e-4)
    Pmax = -np.inf
    vmax = 0.0
    for _ in range(int(T / 1e-3)):
        p.advance(Qth, Qx, 4)
        Pmax = max(Pmax, max(p.y[4:7]))
        vmax = max(vmax, abs(p.y[2]))
    return Pmax, vmax, m, p.y[4]


@settings(max_examples=12, deadline=None)
@given(st.floats(-2.0, 2.0), st.floats(-2.0, 2.0), st.floats(-300.0, 300.0),
       st.floats(-400.0, 400.0))
def test_no_chamber_beyond_the_relief_override(rig, qth, qx, push_th, push_x):
    sup, tr = rig.supply, rig.transformer
    Pmax, vmax, m, _ = _run(rig, qth * tr.Q_max, qx * 1.7e-4, (push_th, push_x))
    J_A_max = max(m.actuators.cylinder.geometry(t)[1] for t in np.linspace(-0.7, 0.7, 29))
    inflow = tr.Q_max + rig.cylinder.A_1 * J_A_max * vmax
    assert Pmax <= sup.P_relief + inflow / sup.relief_gain + 1e3


def test_full_transformer_flow_into_a_stalled_cylinder(rig):
    """Full flow up, pitch at its upper stop: the cap pressure settles at the relief override,
    P_relief + Q_max/k_r (0.83 MPa above cracking), not at an unbounded pressure."""
    sup, tr = rig.supply, rig.transformer
    Pmax, vmax, m, P_end = _run(rig, 2.0 * tr.Q_max, 0.0, (0.0, 0.0), T=1.5)
    bound = sup.P_relief + tr.Q_max / sup.relief_gain
    assert abs(P_end - bound) < 0.01 * (bound - sup.P_relief)  # settled at the override
    J_A = m.actuators.cylinder.geometry(0.6)[1]
    # the transient (the arm bouncing on its stop) adds at most its displaced flow
    assert Pmax <= bound + rig.cylinder.A_1 * 1.2 * J_A * vmax / sup.relief_gain + 1e3
    # without the relief valve (a negligible gain) the pressure runs far past it
    weak = dc.replace(rig, supply=dc.replace(sup, relief_gain=1e-14))
    P_weak, _, _, _ = _run(weak, 2.0 * tr.Q_max, 0.0, (0.0, 0.0), T=1.5)
    assert P_weak > bound + 5e6
