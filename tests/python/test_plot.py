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


def test_plot_draws_actuators_in_the_pictures_styles(root):
    """The cable is the pictures' blue (not the targets' red) and its "T = 20" tag sits above the
    middle of the cable, clear of the clamp at the finger's base."""
    from matplotlib.colors import to_rgb

    style = softmanip._core.render_style()
    colors = style["colors"]
    assert set(colors) >= {"cable", "cavity", "target", "feature", "fixed_handle", "handle"}
    assert colors["cable"] != colors["target"]
    sim = softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / "cable-finger.json")))
    ax = softmanip.plot(sim.statics([20.0]))
    fig = ax.figure
    fig.canvas.draw()
    cable = [line for line in ax.get_lines() if line.get_label() == "cable, T"]
    assert len(cable) == 1
    assert np.allclose(to_rgb(cable[0].get_color()), colors["cable"])
    assert not np.allclose(to_rgb(cable[0].get_color()), colors["target"])
    targets = [c for c in ax.collections if c.get_label() == "targets"]
    assert len(targets) == 1 and np.allclose(targets[0].get_edgecolor()[0][:3], colors["target"])

    tags = [t for t in ax.texts if t.get_text() == "T = 20"]
    assert len(tags) == 1
    renderer = fig.canvas.get_renderer()
    box = tags[0].get_bbox_patch().get_window_extent(renderer)
    # The clamp as drawn: the fixed handle's square markers (s = 14 pt^2), in display pixels.
    clamp = [c for c in ax.collections if c.get_label() == "fixed handle"]
    assert len(clamp) == 1
    centers = ax.transData.transform(clamp[0].get_offsets())
    half = 0.5 * np.sqrt(14.0) * fig.dpi / 72.0
    lo, hi = centers.min(axis=0) - half, centers.max(axis=0) + half
    overlaps = box.x0 < hi[0] and box.x1 > lo[0] and box.y0 < hi[1] and box.y1 > lo[1]
    assert not overlaps, f"label box {box} overlaps the clamp [{lo}, {hi}]"
    # Above the cable's middle, as in the pictures: the tag's center is offset upwards from it.
    center_y = 0.5 * (box.y0 + box.y1)
    cable_y = ax.transData.transform(cable[0].get_xydata()).mean(axis=0)[1]
    assert center_y > cable_y
    plt.close(fig)


def test_plot_draws_a_cavity_in_the_pictures_colors(root):
    from matplotlib.colors import to_rgba

    style = softmanip._core.render_style()
    sim = softmanip.Simulator(softmanip.Scene.load(str(root / "scenes" / "pneumatic-actuator.json")))
    ax = softmanip.plot(sim)
    cavities = [p for p in ax.patches if p.get_label() == "cavity, p"]
    assert len(cavities) == 1
    assert np.allclose(to_rgba(cavities[0].get_edgecolor())[:3], style["colors"]["cavity"])
    assert np.isclose(cavities[0].get_facecolor()[3], style["cavity_fill_alpha"])
    assert any(t.get_text().startswith("p = ") for t in ax.texts)
    plt.close(ax.figure)
