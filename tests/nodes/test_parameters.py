"""Parameters over the ROS parameter services: descriptors, runtime validation by the core."""

from __future__ import annotations

import pytest
from hpa_core.setup_run import load_run
from rclpy.parameter import Parameter

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration


def _call(probe, future, timeout=20.0):
    assert probe.spin_until(future.done, timeout=timeout)
    return future.result()


def test_descriptors_and_runtime_changes(procs, probe):
    from rclpy.parameter_client import AsyncParameterClient

    # a safety envelope of 60 %: rho may go from 7 to 3 while active (default: read-only)
    ctrl = procs.start("controller", [exe("hpa-controller"),
                                      *ros_args("hold", "safety.change_envelope:=0.6")])
    ctrl.wait_line("hpa-controller: ready")
    client = AsyncParameterClient(probe.node, "/hpa/controller")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)

    d = _call(probe, client.describe_parameters(["arm.I_0", "controller.rho", "timing.mode"]))
    i0, rho, mode = d.descriptors
    assert "[kg*m^2]" in i0.description and i0.read_only  # the controller's model: fixed
    assert i0.floating_point_range[0].from_value == 0.0
    assert i0.floating_point_range[0].to_value == 1000.0
    assert "(0, 1000]" in i0.additional_constraints
    assert not rho.read_only
    assert "{realtime, lockstep}" in mode.additional_constraints and mode.read_only

    def set_one(name, value):
        res = _call(probe, client.set_parameters([Parameter(name, value=value)]))
        return res.results[0]

    ok = set_one("controller.rho", 3.0)
    assert ok.successful, ok.reason
    bad = set_one("controller.M_v", [1.0, 2.0, 3.0, 1.0])   # core: not symmetric
    assert not bad.successful and "controller.M_v" in bad.reason
    bad = set_one("controller.rho", -1.0)                    # descriptor range / envelope
    assert not bad.successful
    bad = set_one("controller.rho", 1.0)                     # outside 3 +- 60 %
    assert not bad.successful and "envelope" in bad.reason
    bad = set_one("loop.rate", 500.0)        # read-only after start-up
    assert not bad.successful and "read-only" in bad.reason
    got = _call(probe, client.get_parameters(["controller.rho", "controller.M_v"]))
    assert got.values[0].double_value == 3.0
    assert tuple(got.values[1].double_array_value) == load_run("hold").controller.M_v
    assert ctrl.stop() == 0
    assert "safety parameter changed (active): controller.rho: 7.0 -> 3.0" in ctrl.stderr()


def test_safety_parameters_are_read_only_while_active(procs, probe):
    from hpa_procs.lifecycle import LifecycleClient
    from rclpy.parameter_client import AsyncParameterClient

    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "loop.duration:=1000.0", "plant.wait_subscribers:=0")])
    plant.wait_line("hpa-plant: ready")
    client = AsyncParameterClient(probe.node, "/hpa/plant")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)

    def set_one(name, value):
        return _call(probe, client.set_parameters([Parameter(name, value=value)])).results[0]

    bad = set_one("plant.command_timeout", 10.0)   # a longer watchdog while active
    assert not bad.successful and "read-only while the node is active" in bad.reason
    bad = set_one("transformer.Q_max", 1e-3)        # a device limit
    assert not bad.successful
    ok = set_one("plant.command_timeout", 0.04)    # shorter: always allowed
    assert ok.successful, ok.reason
    lc = LifecycleClient()
    try:
        lc.change("plant", "deactivate")
        ok = set_one("plant.command_timeout", 0.2)  # inactive: the core validates it
        assert ok.successful, ok.reason
        lc.change("plant", "activate")
        bad = set_one("plant.command_timeout", 0.3)
        assert not bad.successful
    finally:
        lc.close()
    assert plant.stop() == 0
    err = plant.stderr()
    assert "parameter change refused: plant.command_timeout" in err
    assert "safety parameter changed (active): plant.command_timeout: 0.05 -> 0.04" in err
    assert "safety parameter changed (inactive): plant.command_timeout: 0.04 -> 0.2" in err


def test_plant_rebuilds_its_model_on_a_valid_rig_change(procs, probe):
    from rclpy.parameter_client import AsyncParameterClient

    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "loop.duration:=1000.0", "plant.wait_subscribers:=0")])
    plant.wait_line("hpa-plant: ready")
    client = AsyncParameterClient(probe.node, "/hpa/plant")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)

    def set_many(*pairs):
        res = _call(probe, client.set_parameters([Parameter(n, value=v) for n, v in pairs]))
        return res.results

    ok = set_many(("friction.enabled", False), ("scenario.environment.payload_mass", 1.0))
    assert all(r.successful for r in ok), [r.reason for r in ok]
    bad = set_many(("arm.I_0", 0.0))  # inside the descriptor range, outside the core's (0, ..]
    assert not bad[0].successful and bad[0].reason.startswith("arm.I_0:")
    bad = set_many(("cylinder.A_2", 2e-3))  # cross-field check of the core (A_2 < A_1)
    assert not bad[0].successful and bad[0].reason.startswith("cylinder.A_2")
    bad = set_many(("arm.theta_min", 0.7))  # a travel limit: a safety parameter
    assert not bad[0].successful and "read-only while the node is active" in bad[0].reason
    bad = set_many(("scenario.sim.seed", 3))
    assert not bad[0].successful and "read-only" in bad[0].reason
    assert plant.stop() == 0
    err = plant.stderr()
    assert "parameters changed: friction.enabled" in err
    assert "parameters changed: scenario.environment.payload_mass" in err
    assert "Traceback" not in err


#: what rclpy declares on every node by itself
RCLPY_OWN = {"use_sim_time", "start_type_description_service"}


def _names(probe, node):
    from rclpy.parameter_client import AsyncParameterClient

    client = AsyncParameterClient(probe.node, node)
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)
    return set(_call(probe, client.list_parameters()).result.names)


def _declared(sections) -> set[str]:
    return {s.name for sec in sections for s in sec.specs()} | {"autostart"}


def test_the_controller_needs_and_declares_no_simulated_world(procs, probe):
    """Only rig.yaml and controller.yaml: it comes up, with no ``scenario.*`` parameter.

    The count is the bar of the one-rig-node issue: about 100 (105 declared: the rig model
    63, ``loop.*`` 4, the gains 28, the node's own 4, ``timing.*`` 5, ``safety.*`` 1) plus
    ``autostart``; it was 158, 64 of them the simulated operator, wall and initial state.
    """
    from hpa_controller_node.node import SECTIONS as CONTROLLER
    from hpa_core.config import config_dir
    from hpa_guidance_node.node import SECTIONS as GUIDANCE

    files = [config_dir() / "rig.yaml", config_dir() / "controller.yaml"]
    args = ["--ros-args", *[a for f in files for a in ("--params-file", str(f))]]
    ctrl = procs.start("controller", [exe("hpa-controller"), *args])
    ctrl.wait_line("hpa-controller: ready")
    names = _names(probe, "/hpa/controller")
    assert not [n for n in names if n.startswith("scenario.")]
    assert names - RCLPY_OWN == _declared(CONTROLLER)
    assert len(names - RCLPY_OWN) == 108, len(names - RCLPY_OWN)
    assert {"loop.rate", "loop.guidance", "controller.rho"} <= names
    # the guidance node (with the scenario files, as the suite starts it) mounts none either
    guide = procs.start("guidance", [exe("hpa-guidance"), *ros_args("guide_circle")])
    guide.wait_line("hpa-guidance: ready")
    names = _names(probe, "/hpa/guidance")
    assert not [n for n in names if n.startswith("scenario.")]
    assert names - RCLPY_OWN == _declared(GUIDANCE)
    assert ctrl.stop() == 0 and guide.stop() == 0


def test_a_moved_parameter_is_refused_with_its_new_name(procs):
    """``scenario.sim.control_rate`` is ``loop.rate`` now: one line naming both, exit 2."""
    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(
        "hold", "scenario.sim.control_rate:=500.0")])
    assert ctrl.wait(timeout=60) == 2
    err = ctrl.stderr()
    assert "scenario.sim.control_rate: moved: it is now loop.rate" in err, err
    assert "Traceback" not in err
