"""The one loader (hpa_core.loader): files and overrides in, the validated run out, every
bad value named with the file (or -p) it came from."""

from __future__ import annotations

import textwrap

import pytest
from hpa_core.config import ControllerParams
from hpa_core.params import ConfigError
from hpa_core.setup_run import default_files, load_run

from hpa_core import loader


def ros_file(tmp_path, body: str, name: str = "p.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(body))
    return p


def test_load_equals_load_run_and_records_origins():
    files = default_files("guide_circle")
    params = loader.read(files, {"controller.rho": 5.0})
    run = params.run()
    assert run == loader.load(files, {"controller.rho": 5.0})
    assert run.controller.rho == 5.0 and run.guidance is not None
    assert run.rig == load_run("guide_circle").rig
    assert params.origins["controller.rho"] == loader.OVERRIDE
    assert params.origins["arm.I_0"] == str(files[0])
    assert params.origins["guidance.flywheel_init"] == str(files[-1])  # the scenario overrides


@pytest.mark.parametrize(("key", "value", "needle"), [
    ("controller.rho", "seven", "controller.rho: expected a number, got 'seven'"),
    ("controller.rhoo", 7.0, "controller.rhoo: unknown parameter (did you mean controller.rho?)"),
    ("controler.rho", 7.0, "controler.rho: unknown parameter (did you mean controller.rho?)"),
    ("scenario.sim.substeps", 2.5, "scenario.sim.substeps: expected an integer"),
    ("timing.mode", "fast", "timing.mode: must be one of {realtime, lockstep}"),  # node schema
    ("controller.M_v", [1.0], "controller.M_v: expected 4 numbers"),
])
def test_a_bad_override_or_file_value_names_parameter_and_origin(key, value, needle, tmp_path):
    files = default_files("hold")
    with pytest.raises(ConfigError) as e:
        loader.read(files, {key: value})
    assert str(e.value) == f"{needle} (from -p)" or str(e.value).startswith(needle), str(e.value)
    assert str(e.value).endswith("(from -p)") and e.value.name == key
    section, _, leaf = key.rpartition(".")
    body = "/**:\n  ros__parameters:\n"
    indent = "    "
    for part in section.split("."):
        body += f"{indent}{part}:\n"
        indent += "  "
    body += f"{indent}{leaf}: {value!r}\n".replace("'", "")
    bad = ros_file(tmp_path, body)
    with pytest.raises(ConfigError) as e:
        loader.read([*files, bad])
    assert str(e.value).endswith(f"(from {bad})") and e.value.source == str(bad)


def test_cross_field_and_required_errors_name_the_origin(tmp_path):
    bad = ros_file(tmp_path, """\
        /**:
          ros__parameters:
            controller:
              M_v: [1.0, 2.0, 3.0, 1.0]
        """)
    with pytest.raises(ConfigError, match=r"^controller\.M_v: must be symmetric.*\(from .*p\.yaml\)$"):
        loader.load([*default_files("hold"), bad])
    with pytest.raises(ConfigError, match=r"^arm\.I_0: missing required parameter"):
        loader.load(default_files("hold")[1:])  # no rig.yaml


def test_node_sections_of_a_file_apply_to_their_node(tmp_path):
    f = ros_file(tmp_path, """\
        /**:
          ros__parameters:
            controller: {rho: 3.0}
        /hpa/controller:
          ros__parameters:
            controller: {rho: 4.0}
        /**/guidance:
          ros__parameters:
            controller: {rho: 5.0}
        """)
    assert loader.read([f], node="/hpa/plant").tree["controller"]["rho"] == 3.0
    assert loader.read([f], node="/hpa/controller").tree["controller"]["rho"] == 4.0
    assert loader.read([f], node="/hpa/guidance").tree["controller"]["rho"] == 5.0


def test_node_settings_are_known_but_not_physics():
    names = loader.known_specs()
    assert {"timing.mode", "plant.wait_subscribers", "controller.watchdog_timeout",
            "guidance_node.rate", "autostart"} <= set(names)
    assert "watchdog_timeout" not in {f for f in ControllerParams.__dataclass_fields__}
    node = {s.key for s in loader.sections() if s.node}
    # driver.*: registered by hpa_driver through the entry point; driver.udp.*: by hpa_udp,
    # the UDP adapter's own section
    assert node == {"node", "timing", "plant", "controller_node", "guidance_node", "safety",
                    "driver", "driver.udp"}
    assert not any(s.node for s in loader.CORE_SECTIONS)
    assert names["controller.watchdog_timeout"].safety  # the hook for read-only-while-active


@pytest.mark.parametrize(("kind", "loop_kind", "effective"), [
    ("loop", "baseline", "baseline"), ("passive", "baseline", "passive"),
    ("none", "passive", "none")])
def test_controller_kind_is_resolved_by_the_run(kind, loop_kind, effective):
    run = loader.load(default_files("hold"), {"controller.kind": kind,
                                              "loop.controller": loop_kind})
    assert run.kind == effective


def test_parse_override():
    assert loader.parse_override("a.b:=[1, 2]") == ("a.b", [1, 2])
    assert loader.parse_override("controller.rho:=seven") == ("controller.rho", "seven")
    with pytest.raises(ConfigError):
        loader.parse_override("no-separator")
