"""Small units of the tools: topic selection, argument splitting, the recorder's parameter values."""

from __future__ import annotations

import pytest
from hpa_bag_tools.cli import split_ros_args
from hpa_bag_tools.node_params import _python_value, parameters_yaml
from hpa_bag_tools.recorder import TopicSelection, progress_bar


def test_default_selection():
    sel = TopicSelection()
    assert sel.is_default
    for topic in ["/hpa", "/hpa/x", "/hpa/a/b", "/clock", "/diagnostics"]:
        assert sel.matches(topic)
    for topic in ["/hpax", "/rosout", "/parameter_events", "/other/hpa", "/hpa/_hidden/x"]:
        assert not sel.matches(topic)


def test_explicit_selection():
    sel = TopicSelection(topics=("a", "/b"), regex="^/r/", exclude="skip")
    assert sel.topics == ("/a", "/b")
    assert sel.matches("/a") and sel.matches("/b") and sel.matches("/r/x")
    assert not sel.matches("/hpa/x") and not sel.matches("/r/skip")
    every = TopicSelection(all_topics=True)
    assert every.matches("/rosout") and not every.matches("/x/_private")
    assert TopicSelection(all_topics=True, include_hidden=True).matches("/x/_private")


def test_split_ros_args():
    own, ros = split_ros_args(["bag", "--remap", "a:=b", "--ros-args", "-p", "x:=1", "--", "-l"])
    assert own == ["bag", "--remap", "a:=b", "-l"]
    assert ros == ["--ros-args", "-p", "x:=1"]
    assert split_ros_args(["x"]) == (["x"], [])


@pytest.mark.parametrize(("value", "expected"), [
    ({"bool_value": True, "type": 1}, True),
    ({"integer_value": -3, "type": 2}, -3),
    ({"double_value": 2.5e-12, "type": 3}, 2.5e-12),
    ({"string_value": "pvfc", "type": 4}, "pvfc"),
    ({"byte_array_value": [b"\x01", b"\xff"], "type": 5}, [1, 255]),
    ({"bool_array_value": [True, False], "type": 6}, [True, False]),
    ({"integer_array_value": [1, 2], "type": 7}, [1, 2]),
    ({"double_array_value": [0.5, -1.0], "type": 8}, [0.5, -1.0]),
    ({"string_array_value": ["a", "b"], "type": 9}, ["a", "b"]),
    ({"type": 0}, None),
])
def test_parameter_values_as_plain_python(value, expected):
    """ParameterValue -> Python through rclpy.parameter.parameter_value_to_python (byte arrays as ints)."""
    from rcl_interfaces.msg import ParameterValue

    got = _python_value(ParameterValue(**value))
    assert got == expected and type(got) is type(expected)
    if isinstance(got, list):
        assert all(type(g) is type(e) for g, e in zip(got, expected, strict=True))
        assert "!!" not in parameters_yaml({"/n": {"x": got}})  # plain YAML, no !!binary


def test_progress_bar_only_on_a_terminal_and_never_with_json(capsys):
    import io

    class Tty(io.StringIO):
        def isatty(self):
            return True

    assert progress_bar(stream=io.StringIO()).disable  # not a terminal
    assert not progress_bar(stream=Tty()).disable
    assert progress_bar(enabled=False, stream=Tty()).disable  # --json
