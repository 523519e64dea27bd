"""softmanip.plot: matplotlib pictures of a result (the Cairo renderer's content, as an Axes)."""

import numpy as np


def plot(result, ax=None, *, color_by_energy=True, edges=True, colorbar=True, cmap="viridis", title=None,
         legend=True):
    """Draws the deformed mesh colored by energy density Psi(F_t) per triangle, the handles (pinned
    nodes and their anchors; fixed handles in gray), cables (polylines to the pull point) and cavities
    (translucent loops), features (green) and targets (red, with correspondence lines).

    result: a StaticsResult, SimulationResult or IkResult (or a Simulator / Scene, drawn at rest).
    ax: a matplotlib Axes (default: a new figure's). Returns the Axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon

    from . import _resolve

    sim, x, u = _resolve(result)
    x = np.asarray(x, dtype=float).reshape(-1, 2)
    if ax is None:
        _, ax = plt.subplots(figsize=(8, 4.5))
    tri = sim.triangles
    if color_by_energy:
        density = np.asarray(sim.energy_densities(x))
        finite = np.isfinite(density)
        shown = np.where(finite, density, np.nanmax(np.where(finite, density, np.nan)) if finite.any() else 0.0)
        pc = ax.tripcolor(x[:, 0], x[:, 1], tri, facecolors=shown, cmap=cmap,
                          edgecolors="k" if edges else "none", linewidth=0.15 if edges else 0.0)
        if colorbar:
            ax.figure.colorbar(pc, ax=ax, label="energy density Ψ", shrink=0.8)
    else:
        ax.triplot(x[:, 0], x[:, 1], tri, color="0.3", linewidth=0.4)

    # Handles: pinned nodes, with their anchors at u (movable) or rest (fixed).
    scene = sim.scene
    handles = list(scene.handles)
    pins = sim.pins
    if pins:
        anchors = np.asarray(sim.pin_anchors(u))
        for k, (i, h) in enumerate(pins):
            fixed = handles[h].fixed
            color = "0.45" if fixed else "tab:orange"
            ax.plot([x[i, 0], anchors[k, 0]], [x[i, 1], anchors[k, 1]], color=color, linewidth=0.8)
        movable = [k for k, (_, h) in enumerate(pins) if not handles[h].fixed]
        fixed = [k for k, (_, h) in enumerate(pins) if handles[h].fixed]
        if movable:
            nodes = [pins[k][0] for k in movable]
            ax.scatter(x[nodes, 0], x[nodes, 1], s=14, color="tab:orange", zorder=4, label="handle pins")
        if fixed:
            nodes = [pins[k][0] for k in fixed]
            ax.scatter(x[nodes, 0], x[nodes, 1], s=14, marker="s", color="0.45", zorder=4, label="fixed handle")

    # Actuators at x: cables as polylines, cavities as translucent loops.
    names = sim.control_names
    u = np.asarray(u, dtype=float)
    cable_k = cavity_k = 0
    for kind, pts, closed in sim.actuator_polylines(x):
        pts = np.asarray(pts)
        if kind == "cavity" or closed:
            ax.add_patch(Polygon(pts, closed=True, facecolor="tab:cyan", alpha=0.3, edgecolor="tab:blue",
                                 label="cavity" if cavity_k == 0 else None))
            value = _control_of(names, u, f"cavity {cavity_k} pressure")
            if value is not None:
                c = pts.mean(axis=0)
                ax.annotate(f"p = {value:.3g}", c, ha="center", fontsize=8, color="tab:blue")
            cavity_k += 1
        else:
            ax.plot(pts[:, 0], pts[:, 1], color="tab:red", linewidth=1.6, label="cable" if cable_k == 0 else None)
            value = _control_of(names, u, f"cable {cable_k} tension")
            if value is not None:
                ax.annotate(f"T = {value:.3g}", pts[0], fontsize=8, color="tab:red")
            cable_k += 1

    # Features and targets.
    features = list(scene.features)
    if features:
        s = np.array([sum(w * x[n] for n, w in zip(f.nodes, f.weights)) for f in features])
        targets = getattr(result, "targets", None)
        targets = np.asarray(scene.targets if targets is None else targets, dtype=float).reshape(-1, 2)
        if len(targets) == len(s):
            ax.add_collection(LineCollection(np.stack([s, targets], axis=1), colors="tab:red", linestyles="dashed",
                                             linewidths=0.8))
            ax.scatter(targets[:, 0], targets[:, 1], marker="x", s=40, color="tab:red", zorder=5, label="targets")
        ax.scatter(s[:, 0], s[:, 1], s=30, color="tab:green", zorder=5, label="features")

    ax.set_aspect("equal", adjustable="datalim")  # keep the Axes' box, widen the data limits
    ax.autoscale_view()
    ax.margins(0.08)
    if title is not None:
        ax.set_title(title)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=7)
    return ax


def _control_of(names, u, name):
    try:
        return float(u[list(names).index(name)])
    except (ValueError, IndexError):
        return None
