"""The actuators as one generic list: Scene.actuators / add_actuator over every registered kind
(softmanip.actuator_kinds()), alongside the typed scene.cables and scene.cavities views."""

import json

import numpy as np
import pytest

import softmanip
from softmanip import _core


def test_kinds_table_lists_every_kind_with_its_draw_style():
    kinds = _core.actuator_kinds()
    names = [k["name"] for k in kinds]
    assert names[:2] == ["cable", "cavity"]  # the order of u
    style = _core.render_style()
    for k in kinds:
        assert k["json_key"] and k["label"] and k["description"]
        assert tuple(k["color"]) == tuple(style["colors"][k["name"]])
        assert all(0.0 <= c <= 1.0 for c in k["color"])


def test_add_actuator_parses_an_entry_against_the_scene_and_writes_it_back():
    s = softmanip.Scene()
    cable = s.add_actuator("cable", {"points": [{"node": 4}, {"node": 85}], "tension_range": [0, 5]})
    assert cable.kind == "cable"
    assert s.num_controls == 7
    assert [a.kind for a in s.actuators] == ["cable"]
    d = s.actuators[0].to_dict()
    assert d["tension_range"] == [0, 5] and len(d["points"]) == 2
    assert json.loads(s.actuators[0].to_json()) == d
    # The typed view sees the same actuator, edited in place.
    assert len(s.cables) == 1 and s.cables[0].tension_range == (0.0, 5.0)
    s.cables[0].tension_range = (0.0, 8.0)
    assert s.actuators[0].to_dict()["tension_range"] == [0, 8]
    # Through the scene's JSON and back, the same scene (the control resized by hand, as after
    # appending to scene.cables).
    s.control = np.zeros(s.num_controls)
    back = softmanip.Scene.from_json(s.to_json())
    assert back.to_json() == s.to_json()
    assert back.control_names[-1] == "cable 0 tension"


def test_bad_entries_are_value_errors_at_their_json_path():
    s = softmanip.Scene()
    with pytest.raises(ValueError, match="/cables/0/points"):
        s.add_actuator("cable", {"tension_range": [0, 5]})
    with pytest.raises(ValueError, match="/cavities/0/nodes/1"):
        s.add_actuator("cavity", {"nodes": [30, 9999, 34]})
    with pytest.raises(ValueError, match="unknown actuator kind 'rope'"):
        s.add_actuator("rope", {})


def test_actuators_assign_and_plot_in_their_kinds_styles():
    s = softmanip.Scene()
    s.add_actuator("cavity", {"nodes": [30, 33, 34, 31], "pressure_range": [-50, 50]})
    s.add_actuator("cable", {"points": [{"node": 4}, {"node": 85}]})
    copy = s.copy()
    copy.actuators = [a for a in copy.actuators if a.kind == "cable"]
    assert [a.kind for a in copy.actuators] == ["cable"] and len(s.actuators) == 2
    s.control = np.zeros(s.num_controls)
    sim = softmanip.Simulator(s)
    assert sim.control_names[-2:] == ["cable 0 tension", "cavity 0 pressure"]  # kinds in table order
    assert len(sim.actuator_controls) == 2
    u = np.zeros(sim.num_controls)
    ax = softmanip.plot(sim.statics(u))
    labels = {line.get_label() for line in ax.lines} | {p.get_label() for p in ax.patches}
    assert {"cable, T", "cavity, p"} <= labels
