"""The force actuator from Python: added through the generic Scene.add_actuator, its control is
the last entry of u, and it lifts the bar's end as the equivalent nodal load does."""

import numpy as np

import softmanip


def _clamped_bar():
    s = softmanip.Scene.from_json('{"handles": [{"box": [[-0.01, 0.44], [0.01, 0.56]], "fixed": true}]}')
    return s


def test_a_force_lifts_the_end_as_the_equivalent_load():
    s = _clamped_bar()
    force = s.add_actuator("force", {"node": 88, "direction": [0, 2], "range": [-1, 1]})
    assert force.kind == "force"
    assert force.to_dict() == {"nodes": [88], "weights": [1.0], "direction": [0, 2], "range": [-1, 1]}
    s.control = np.zeros(s.num_controls)
    sim = softmanip.Simulator(s)
    assert sim.control_names == ["force 0 magnitude"]
    lifted = np.asarray(sim.statics([0.5]).positions)
    loaded = softmanip.Scene.from_json('{"handles": [{"box": [[-0.01, 0.44], [0.01, 0.56]], "fixed": true}], '
                                       '"loads": [{"node": 88, "force": [0, 0.5]}]}')
    reference = np.asarray(softmanip.Simulator(loaded).statics().positions)
    assert np.allclose(lifted, reference, rtol=0, atol=1e-10)
    assert lifted[88, 1] > np.asarray(sim.statics([0.0]).positions)[88, 1] + 1e-3
    # Drawn in its kind's style: an open arrow labelled "f".
    ax = softmanip.plot(sim.statics([0.5]))
    assert "force, f" in {line.get_label() for line in ax.lines}
