"""Every config value is validated on load; every shipped config file loads."""

import textwrap

import pytest
from hpa_core.config import RigConfig, config_dir
from hpa_core.loader import read
from hpa_core.params import ConfigError, iter_specs
from hpa_core.setup_run import load_run


def shipped_files():
    # ROS parameter files; config/sweeps/ holds sweep files (tests/sweep/test_spec.py)
    files = sorted(f for f in config_dir().rglob("*.yaml") if f.parent.name != "sweeps")
    assert len(files) >= 4
    return files


@pytest.mark.parametrize("path", shipped_files(), ids=lambda p: p.name)
def test_shipped_config_file_loads(path):
    tree = read([path]).tree
    assert tree, path
    if path.parent.name == "scenarios":
        run = load_run(path)
        assert run.scenario.name == path.stem
    if path.name == "rig.yaml":
        read(base=tree).section("rig")
    if path.name == "controller.yaml":
        read(base=tree).section("controller")


def write(tmp_path, body):
    p = tmp_path / "p.yaml"
    p.write_text(textwrap.dedent(body))
    return p


def base_tree():
    return read([config_dir() / "rig.yaml", config_dir() / "controller.yaml"]).tree


@pytest.mark.parametrize(
    "dotted, value, words",
    [
        ("arm.I_0", -2.0, "outside the allowed range"),
        ("arm.m_x", 0.0, "outside the allowed range"),
        ("fluid.alpha", 0.9, "outside the allowed range"),
        ("cylinder.A_2", 2e-3, "smaller than A_1"),
        ("fluid.model", "magic", "must be one of"),
        ("friction.enabled", "yes", "true/false"),
        ("arm.x_max", 0.3, "greater than x_min"),
        ("cylinder.theta_0", 0.3, "J_A > 0"),
        ("controller.M_v", [3.0, 0.0, 0.0, -6.0], "positive definite"),
        ("controller.M_v", [3.0, 1.0, 0.0, 6.0], "symmetric"),
        ("controller.shape_gain", [1.0, 2.0, 2.0, 1.0], "positive definite"),
        ("controller.sigma", -1.0, "outside the allowed range"),
        ("controller.M_v", [1.0], "expected 4 numbers"),
        ("controller.F_E1_margin", 0.5, "outside the allowed range"),
        ("controller.virtual_speed_fraction", 0.0, "outside the allowed range"),
        ("sensors.noise_force", float("nan"), "finite"),
    ],
)
def test_bad_value_names_the_parameter(dotted, value, words):
    tree = base_tree()
    sec, key = dotted.split(".")
    tree[sec][key] = value
    with pytest.raises(ConfigError) as e:
        read(base=tree).section("rig") if sec != "controller" else read(base=tree).section("controller")
    assert str(e.value).startswith(dotted), str(e.value)
    assert words in str(e.value)


def test_missing_and_unknown_keys():
    tree = base_tree()
    del tree["motor"]["D_m"]
    with pytest.raises(ConfigError, match=r"^motor\.D_m: missing required"):
        read(base=tree).section("rig")
    tree = base_tree()
    tree["arm"]["I0"] = 1.0
    with pytest.raises(ConfigError, match=r"^arm\.I0: unknown parameter"):
        read(base=tree).section("rig")


def test_yaml_file_errors_name_the_parameter(tmp_path):
    p = write(tmp_path, """
        /**:
          ros__parameters:
            loop:
              rate: -5.0
    """)
    with pytest.raises(ConfigError, match=r"^loop\.rate"):
        read([p]).section("loop")
    bad = write(tmp_path, "just: [text\n")
    with pytest.raises(ConfigError):
        read([bad])


def test_every_parameter_has_units_and_description():
    specs = list(iter_specs(RigConfig))
    assert len(specs) > 55
    for s in specs:
        assert s.units and s.description, s.name
    assert {s.name for s in specs} >= {"arm.I_0", "fluid.E_l", "valve.omega_n"}


def test_ros_style_floats_parse(tmp_path):
    p = write(tmp_path, """
        /**:
          ros__parameters:
            loop:
              duration: 2e0
    """)
    assert read([p]).section("loop").duration == 2.0


def test_parameter_reference_is_current():
    from hpa_core.paramdoc import render

    doc = config_dir().parent / "docs" / "parameters.md"
    assert doc.read_text() == render(), "regenerate: python -m hpa_core.paramdoc > docs/parameters.md"
