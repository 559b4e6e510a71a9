"""Every output of the loop is a lifecycle publisher: it publishes only while the node is active.

The nodes are built in this process (the test's own rclpy context) and driven through the
lifecycle transitions. Every publisher a node creates in configure, but ``/diagnostics``
(an inactive node still reports), is an ``rclpy.lifecycle.LifecyclePublisher``, disabled
while inactive, enabled once active and disabled again after deactivate; cleanup destroys
them and takes them out of the node's managed entities. So no callback has to ask
``if not self.active`` before it publishes.
"""

from __future__ import annotations

import pytest

from .conftest import ros_args

pytestmark = pytest.mark.integration

SERVICE = {"/diagnostics", "/rosout", "/parameter_events"}


def _outputs(node, before):
    return {p.topic_name: p for p in node.publishers if p not in before
            and p.topic_name not in SERVICE}


@pytest.mark.parametrize(("module", "cls", "scenario", "extra", "want"), [
    ("hpa_controller_node.node", "ControllerNode", "hold", (),
     {"/hpa/flow_command", "/hpa/controller_state"}),
    ("hpa_guidance_node.node", "GuidanceNode", "guide_circle", (),
     {"/hpa/guidance_force", "/hpa/guidance_state", "/hpa/markers"}),
    ("hpa_driver.node", "PlantNode", "hold", ("plant.in_process:=true",),
     {"/hpa/joint_states", "/hpa/pressures", "/hpa/handle_wrench", "/hpa/sim/ground_truth",
      "/hpa/flow_command", "/hpa/controller_state", "/hpa/markers"}),
])
def test_loop_outputs_are_lifecycle_publishers(ros_env, module, cls, scenario, extra, want):
    import importlib

    import rclpy
    from rclpy.lifecycle import LifecyclePublisher

    args = ros_args(scenario, "autostart:=false", "timing.mode:=realtime", *extra)
    rclpy.init(args=["test", *args], domain_id=int(ros_env["ROS_DOMAIN_ID"]))
    try:
        node = getattr(importlib.import_module(module), cls)()
        node.ros_argv = ["test", *args]
        before = set(node.publishers)
        node.trigger_configure()
        assert node.state_label == "inactive", node.config_error
        outs = _outputs(node, before)
        assert set(outs) == want, set(outs)
        assert all(isinstance(p, LifecyclePublisher) for p in outs.values())
        assert not any(p.is_activated for p in outs.values())  # inactive: nothing goes out
        node.trigger_activate()
        assert all(p.is_activated for p in outs.values())
        node.trigger_deactivate()
        assert not any(p.is_activated for p in outs.values())
        node.trigger_cleanup()
        assert not _outputs(node, before)
        assert not [e for e in node._managed_entities if isinstance(e, LifecyclePublisher)]
        node.destroy_node()
    finally:
        rclpy.shutdown()
