"""hpa_ros glue without processes: conversions are exact, the input gate counts reasons,
descriptors carry units and ranges."""

from __future__ import annotations

import math

import pytest
from builtin_interfaces.msg import Time
from hpa_core.config import ArmParams, RigConfig
from hpa_core.params import iter_specs
from hpa_core.sensors import Measurement
from hpa_ros.parameters import Section, descriptor_for, help_text
from hpa_ros.schema import PlantNodeParams, TimingParams
from rcl_interfaces.msg import ParameterType

from hpa_ros import convert, inputs


def test_measurement_round_trip_is_exact():
    m = Measurement(0.123, (0.1 + 1e-17, 0.6543210987654321), (-1e-300, 2.5e10),
                    (1.0e6 / 3.0, 3.0e5, 3.5e6 + 0.1, math.pi), (1.0 / 7.0, -2.0 / 3.0))
    stamp = convert.ns_to_time(123_000_000)
    js, pr, wr = convert.measurement_to_msgs(m, stamp, (1.5, -2.5))
    assert js.header.frame_id == "hpa_base" and list(js.effort) == [1.5, -2.5]
    assert wr.wrench.force.x == m.F_handle[0] and wr.wrench.force.z == m.F_handle[1]
    back = convert.msgs_to_measurement(js, pr, wr)
    assert back.q == m.q and back.qd == m.qd and back.pressures == m.pressures
    assert back.F_handle == m.F_handle and back.t == 0.123


def test_labelled_values_accepts_a_permutation():
    msg = convert.labelled(Time(), ("reach_flow", "pitch_flow"), (2.0, 1.0))
    assert convert.labelled_values(msg, ("pitch_flow", "reach_flow")) == [1.0, 2.0]


@pytest.mark.parametrize(("k", "rate", "ns"), [(0, 1000.0, 0), (1, 1000.0, 1_000_000),
                                               (7, 3000.0, 2_333_333), (10**6, 1000.0, 10**12)])
def test_sample_stamps(k, rate, ns):
    assert convert.sample_stamp_ns(k, rate) == ns
    assert convert.time_to_ns(convert.ns_to_time(ns)) == ns


def test_gate_reasons_and_counts():
    g = inputs.InputGate(max_age_ns=0)
    problem = inputs.joint_state_problem

    def js(ns, q=(0.0, 0.6), names=("pitch", "reach")):
        m = convert.labelled(convert.ns_to_time(ns), names, q)
        m.velocity = [0.0, 0.0]
        return m

    assert g.check("js", js(10), problem) is None
    assert g.check("js", js(10), problem) == "duplicate"
    assert g.check("js", js(5), problem) == "out_of_order"
    assert g.check("js", js(20, q=(math.nan, 0.6)), problem) == "non_finite"
    assert g.check("js", js(20, names=("pitch", "x")), problem) == "names"
    assert g.check("js", js(20, q=(1.0,)), problem) == "length"
    assert g.check("js", js(20), problem, expected_ns=30) == "out_of_order"
    assert g.check("js", js(40), problem, expected_ns=30) == "unexpected"
    assert g.check("js", js(30), problem, expected_ns=30) is None
    kv = dict(g.key_values())
    assert kv["inputs rejected"] == "6"  # duplicates are counted apart
    assert kv["js rejected duplicate"] == "1" and kv["js accepted"] == "2"
    old = inputs.InputGate(max_age_ns=100)
    assert old.check("js", js(10), problem, now_ns=200) == "stale"


def test_controller_state_may_hold_nan_elsewhere():
    m = convert.controller_state(Time(), {"V_L_0": 0.1, "V_L_1": 0.2, "W": math.nan})
    assert inputs.controller_state_problem(m, ("V_L_0", "V_L_1")) is None
    m.position[1] = math.inf
    assert inputs.controller_state_problem(m, ("V_L_0", "V_L_1")) == "non_finite"


def test_descriptors_from_the_schema():
    specs = {s.name: s for s in iter_specs(RigConfig)}
    d = descriptor_for(specs["arm.I_0"], read_only=True)
    assert d.type == ParameterType.PARAMETER_DOUBLE and d.dynamic_typing and d.read_only
    assert d.description == "pitch base inertia about the pivot [kg*m^2]"
    assert (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0, 1e3)
    n = {s.name: s for s in iter_specs(PlantNodeParams, "plant.")}["plant.wait_subscribers"]
    d = descriptor_for(n)
    assert d.integer_range[0].from_value == 0 and d.integer_range[0].to_value == 100
    assert "default: 1" in d.additional_constraints
    t = {s.name: s for s in iter_specs(TimingParams, "timing.")}["timing.mode"]
    assert "{realtime, lockstep}" in descriptor_for(t).additional_constraints


def test_section_build_uses_only_its_own_keys():
    sec = Section("arm", ArmParams, "arm.")
    arm = sec.build({f"arm.{k}": v for k, v in dict(
        I_0=2, m0_l0=4.0, m_x=10.0, J_m=1e-4, g=9.81, theta_min=-0.6, theta_max=0.6,
        x_min=0.4, x_max=0.9).items()})
    assert arm.I_0 == 2.0 and isinstance(arm.I_0, float)
    assert "arm.I_0 [kg*m^2]" in help_text([sec])


def test_interfaces_doc_matches_the_schema_and_topics():
    from hpa_ros.schema import node_sections

    from hpa_ros import topics

    from .conftest import ROOT

    doc = (ROOT / "docs" / "interfaces.md").read_text()
    # the node-only parameters are in the generated docs/parameters.md (tests/core keeps it
    # current); interfaces.md points there
    params = (ROOT / "docs" / "parameters.md").read_text()
    assert "## Node settings" in params and "parameters.md#node-settings" in doc
    for sec in node_sections():
        assert f"### {sec.title}" in params, sec.title
    for name in (topics.JOINT_STATES, topics.PRESSURES, topics.HANDLE_WRENCH,
                 topics.FLOW_COMMAND, topics.GUIDANCE_FORCE, topics.CONTROLLER_STATE,
                 topics.GUIDANCE_STATE, topics.MARKERS):
        assert f"`/hpa/{name}`" in doc, name
    for name in (topics.DIAGNOSTICS, topics.CLOCK, *topics.PRESSURE_NAMES, *topics.FLOW_NAMES):
        assert name in doc, name
