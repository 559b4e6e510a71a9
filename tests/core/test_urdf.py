"""The shipped URDF: current with the rig, loadable by a URDF library, same kinematics as the core."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yourdfpy
from hpa_core.arm import Arm
from hpa_core.urdf import DEFAULT_OUTPUT, urdf

from ..nodes.conftest import ROOT

SHIPPED = ROOT / DEFAULT_OUTPUT


def test_shipped_urdf_is_generated_from_the_rig(rig):
    assert SHIPPED.read_text() == urdf(rig.arm), "stale: run python -m hpa_core.urdf"


@pytest.fixture(scope="module")
def model():
    return yourdfpy.URDF.load(str(SHIPPED), build_scene_graph=True, load_meshes=False)


def test_joints_are_named_and_limited_as_the_rig(model, rig):
    joints = model.joint_map
    assert list(model.actuated_joint_names) == ["pitch", "reach"]  # as /hpa/joint_states
    assert joints["pitch"].type == "revolute" and joints["reach"].type == "prismatic"
    assert (joints["pitch"].limit.lower, joints["pitch"].limit.upper) == (rig.arm.theta_min,
                                                                          rig.arm.theta_max)
    assert (joints["reach"].limit.lower, joints["reach"].limit.upper) == (rig.arm.x_min,
                                                                          rig.arm.x_max)
    assert model.base_link == "hpa_base"


def test_forward_kinematics_equal_the_core_tip_over_the_workspace(model, rig):
    a = rig.arm
    worst = 0.0
    for theta in np.linspace(a.theta_min, a.theta_max, 9):
        for x in np.linspace(a.x_min, a.x_max, 7):
            model.update_cfg({"pitch": float(theta), "reach": float(x)})
            T = model.get_transform("handle", "hpa_base")
            X, Y = Arm.tip_f(float(theta), float(x))
            # interfaces: tip X -> x, tip Y (up) -> z, y normal to the plane of motion
            worst = max(worst, abs(T[0, 3] - X), abs(T[2, 3] - Y), abs(T[1, 3]))
    assert worst < 1e-12
    # a sign error of the pitch axis would put the tip below the pivot for theta > 0
    model.update_cfg({"pitch": 0.5, "reach": 0.6})
    assert model.get_transform("handle", "hpa_base")[2, 3] == pytest.approx(0.6 * math.sin(0.5))
