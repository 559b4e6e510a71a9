"""The HPA node suite on one scenario, for a full ROS 2 install: ``ros2 launch``.

The same suite as ``scripts/run_suite.sh``: the controller, the guidance when the scenario
sets ``loop.guidance``, the simulated plant, optionally the bag recorder, plus
``robot_state_publisher`` with the arm's URDF (``share/hpa_description/urdf/hpa.urdf``) so
RViz shows the arm. Every node gets the same parameter files, from the installed
``share/hpa_core/config`` and in ``run_suite.sh``'s order (later files win)::

    rig.yaml controller.yaml guidance.yaml scenarios/SCENARIO.yaml [params_file]

then ``timing.mode:=MODE``. Usage (after ``colcon build`` and ``. install/setup.bash``)::

    ros2 launch hpa_bringup suite.launch.py scenario:=amplify_sine
    ros2 launch hpa_bringup suite.launch.py scenario:=guide_circle mode:=realtime record:=runs/g1

The plant ends the run after ``loop.duration``; its exit shuts the launch down.
Differences from ``run_suite.sh``: all nodes start at once (in lock-step the plant still waits
for its subscribers, ``plant.wait_subscribers``, which counts robot_state_publisher too), and
there is no ``--no-plant``.
"""

from __future__ import annotations

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, EmitEvent, OpaqueFunction, RegisterEventHandler
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

#: the parameter files under share/hpa_core/config, in this order (hpa_core.setup_run.default_files)
CONFIG_FILES = ("rig.yaml", "controller.yaml", "guidance.yaml")
#: where a scenario NAME is looked up: share/hpa_core/config/scenarios/NAME.yaml
SCENARIO_DIR = "scenarios"
#: the arm's model, in share/hpa_description
URDF_FILE = "urdf/hpa.urdf"
DEFAULT_SCENARIO = "amplify_sine"
MODES = ("lockstep", "realtime")


def _scenario_file(config: str, scenario: str) -> str:
    if scenario.endswith((".yaml", ".yml")) and os.path.exists(scenario):
        return os.path.abspath(scenario)
    path = os.path.join(config, SCENARIO_DIR, scenario + ".yaml")
    if not os.path.exists(path):
        known = sorted(f[:-5] for f in os.listdir(os.path.join(config, SCENARIO_DIR))
                       if f.endswith(".yaml"))
        raise RuntimeError(f"no scenario {scenario!r}; known: {', '.join(known)}")
    return path


def _suite(context, *args, **kwargs):  # noqa: ARG001 - OpaqueFunction's signature
    from hpa_core.loader import read

    scenario = LaunchConfiguration("scenario").perform(context)
    mode = LaunchConfiguration("mode").perform(context)
    record = LaunchConfiguration("record").perform(context)
    extra = LaunchConfiguration("params_file").perform(context)
    if mode not in MODES:
        raise RuntimeError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
    config = os.path.join(get_package_share_directory("hpa_core"), "config")
    files = [os.path.join(config, f) for f in CONFIG_FILES]
    files = [f for f in files if os.path.exists(f) or os.path.basename(f) != "guidance.yaml"]
    files.append(_scenario_file(config, scenario))
    if extra:
        files.append(os.path.abspath(extra))
    # the same decision as run_suite.sh: the core reads loop.guidance from the files
    guidance = read(files).section("loop").guidance
    lockstep = mode == "lockstep"
    parameters = [*files, {"timing.mode": mode}]
    with open(os.path.join(get_package_share_directory("hpa_description"), URDF_FILE)) as f:
        urdf = f.read()

    actions = []
    subscribers = 2  # /hpa/joint_states: the controller and robot_state_publisher ...
    if record:
        actions.append(Node(package="hpa_bag_tools", executable="hpa-record", name="hpa_recorder",
                            arguments=["-o", record],
                            parameters=[{"use_sim_time": lockstep}], output="screen"))
        subscribers += 1  # ... the recorder ...
    actions.append(Node(package="hpa_controller_node", executable="hpa-controller",
                        parameters=parameters, output="screen"))
    if guidance:
        actions.append(Node(package="hpa_guidance_node", executable="hpa-guidance",
                            parameters=parameters, output="screen"))
        subscribers += 1  # ... and the guidance
    actions.append(Node(package="robot_state_publisher", executable="robot_state_publisher",
                        namespace="hpa",  # subscribes to /hpa/joint_states
                        parameters=[{"robot_description": urdf, "use_sim_time": lockstep}],
                        output="screen"))
    plant = Node(package="hpa_plant_node", executable="hpa-plant", output="screen",
                 parameters=[*parameters, {"plant.wait_subscribers": subscribers,
                                           "plant.wait_truth_subscribers": 1 if record else 0}])
    actions.append(plant)
    actions.append(RegisterEventHandler(OnProcessExit(
        target_action=plant,
        on_exit=[EmitEvent(event=Shutdown(reason="the plant finished the scenario"))])))
    return actions


def generate_launch_description() -> LaunchDescription:
    """The launch arguments ``scenario``, ``mode``, ``record``, ``params_file`` and the suite."""
    return LaunchDescription([
        DeclareLaunchArgument("scenario", default_value=DEFAULT_SCENARIO,
                              description="a name under share/hpa_core/config/scenarios, or a "
                                          "YAML path"),
        DeclareLaunchArgument("mode", default_value="lockstep", choices=list(MODES),
                              description="lockstep: deterministic, /clock from the plant; "
                                          "realtime: wall-clock 1 kHz"),
        DeclareLaunchArgument("record", default_value="",
                              description="bag directory for hpa-record (empty: no recording)"),
        DeclareLaunchArgument("params_file", default_value="",
                              description="one more parameter file, applied last (overrides)"),
        OpaqueFunction(function=_suite),
    ])
