"""The shipped Foxglove layout: current with the core's names, and every path in a real bag.

A lock-step suite run is recorded (plant, controller, recorder: the bag a user opens), then
every topic and field path the layout plots is resolved in that bag's messages, and each
labelled series is checked to point at the element of that name.
"""

from __future__ import annotations

import json
import re

from hpa_analysis.foxglove import DEFAULT_OUTPUT, PASSIVITY_TOPIC, layout, layout_paths
from hpa_bag.reader import BagReader

from .conftest import ROOT

SHIPPED = ROOT / DEFAULT_OUTPUT


def test_shipped_layout_is_the_generated_one():
    assert json.loads(SHIPPED.read_text()) == layout(), (
        "config/foxglove/hpa_layout.json is stale: run python -m hpa_analysis.foxglove")


def _first(reader: BagReader, topic: str):
    return next(m.msg for m in reader.messages(topics=[topic]))


def test_every_layout_path_exists_in_a_recorded_bag(procs, tmp_path):
    bag = tmp_path / "bag"
    p = procs.start("suite", ["bash", str(ROOT / "scripts/run_suite.sh"), "amplify_sine",
                              "--domain", procs.env["ROS_DOMAIN_ID"], "--record", str(bag),
                              "--logs", str(procs.log_dir / "suite"),
                              "--", "-p", "loop.duration:=0.3"])
    assert p.wait(timeout=180) == 0, p.stderr()
    reader = BagReader(bag)
    doc = json.loads(SHIPPED.read_text())
    paths = layout_paths(doc)
    assert len(paths) >= 15
    for topic, field, label in paths:
        if topic == PASSIVITY_TOPIC:
            continue  # the user script's output: checked through its inputs below
        assert topic in reader.topics, topic
        if not field:
            continue
        msg = _first(reader, topic)
        m = re.fullmatch(r"(\w+)\[(\d+)\]", field)
        assert m, field
        values = getattr(msg, m.group(1))
        index = int(m.group(2))
        assert index < len(values), (topic, field, len(values))
        names = list(msg.name)
        if label in names:
            assert names[index] == label, (topic, field, label, names[index])
        else:  # joint_states: "pitch velocity" -> name "pitch"
            assert names[index] == label.split()[0], (topic, field, label)
    # the passivity script: its inputs are in the bag with every name it reads
    script = doc["userNodes"]["hpa_passivity"]["sourceCode"]
    inputs = json.loads(re.search(r"export const inputs = (\[.*?\]);", script).group(1))
    assert set(inputs) <= set(reader.topics)
    assert f'export const output = "{PASSIVITY_TOPIC}"' in script
    wanted = set(re.findall(r'value\(msg, "(\w+)"\)', script))
    wanted |= {f"{stem}_{i}" for stem in re.findall(r"value\(msg, `(\w+)_\$\{i\}`\)", script)
               for i in (0, 1)}
    assert {"V_L_0", "V_L_1", "W", "F_human_0", "F_env_1"} <= wanted
    have = set()
    for topic in inputs:
        have |= set(_first(reader, topic).name)
    assert wanted <= have, wanted - have
    # the 3D panel's markers carry the frame the panel follows
    markers = _first(reader, "/hpa/markers")
    assert markers.markers and markers.markers[0].header.frame_id == doc["configById"]["3D!arm"]["followTf"]
