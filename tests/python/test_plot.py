"""softmanip.plot (matplotlib, Agg) and softmanip.render (the library's Cairo renderer)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

import softmanip  # noqa: E402


@pytest.mark.parametrize("scene", ["default", "cable-cavity", "cable-finger", "pneumatic-actuator"])
def test_plot_returns_axes(root, scene, tmp_path):
    path = "default" if scene == "default" else str(root / "scenes" / f"{scene}.json")
    sim = softmanip.Simulator(softmanip.Scene.load(path))
    r = sim.statics()
    ax = softmanip.plot(r)
    assert isinstance(ax, matplotlib.axes.Axes)
    assert ax.collections  # the mesh (tripcolor) at least
    ax.figure.savefig(tmp_path / "plot.png", dpi=60)
    plt.close(ax.figure)


def test_plot_into_given_axes_and_other_inputs():
    sim = softmanip.Simulator(softmanip.Scene.default())
    fig, (a, b, c) = plt.subplots(1, 3)
    assert softmanip.plot(sim.ik(targets=[[0.2, 0.55], [0.8, 0.5]]), ax=a) is a
    assert softmanip.plot(sim.simulate(np.zeros(6), steps=2), ax=b, colorbar=False) is b
    assert softmanip.plot(softmanip.Scene.default(), ax=c, color_by_energy=False) is c
    plt.close(fig)


def test_render_png_and_svg(tmp_path):
    sim = softmanip.Simulator(softmanip.Scene.default())
    r = sim.statics([0.1, 0, 0, 0, 0.2, 0])
    png = softmanip.render(r, tmp_path / "s.png", title="statics")
    assert open(png, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
    svg = softmanip.render(r, str(tmp_path / "s.svg"), width=400, height=300)
    assert "<svg" in open(svg).read(400)
