"""softmanip.plot: matplotlib pictures of a result (the Cairo renderer's content, as an Axes)."""

import numpy as np


def plot(result, ax=None, *, color_by_energy=True, edges=True, colorbar=True, cmap="viridis", title=None,
         legend=True):
    """Draws the deformed mesh colored by energy density Psi(F_t) per triangle, the handles (pinned
    nodes and their anchors; fixed handles in gray), the actuators in their kinds' draw styles
    (softmanip._core.actuator_kinds(): cables blue polylines to the pull point with their tension
    "T = ..." above the middle, cavities translucent purple loops with "p = ...", …),
    features (green) and targets (red rings, with correspondence lines). The colors and the label
    placement are the Cairo pictures' (softmanip.render, `softmanip render`), read from
    softmanip._core.render_style().

    result: a StaticsResult, SimulationResult or IkResult (or a Simulator / Scene, drawn at rest).
    ax: a matplotlib Axes (default: a new figure's). Returns the Axes.
    """
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Polygon

    from . import _core, _resolve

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

    style = _core.render_style()
    colors = style["colors"]

    # Handles: pinned nodes, with their anchors at u (movable) or rest (fixed).
    scene = sim.scene
    handles = list(scene.handles)
    pins = sim.pins
    if pins:
        anchors = np.asarray(sim.pin_anchors(u))
        for k, (i, h) in enumerate(pins):
            color = colors["fixed_handle"] if handles[h].fixed else colors["handle"]
            ax.plot([x[i, 0], anchors[k, 0]], [x[i, 1], anchors[k, 1]], color=color, linewidth=0.8)
        movable = [k for k, (_, h) in enumerate(pins) if not handles[h].fixed]
        fixed = [k for k, (_, h) in enumerate(pins) if handles[h].fixed]
        if movable:
            nodes = [pins[k][0] for k in movable]
            ax.scatter(x[nodes, 0], x[nodes, 1], s=14, color=colors["handle"], zorder=4, label="handle pins")
        if fixed:
            nodes = [pins[k][0] for k in fixed]
            ax.scatter(x[nodes, 0], x[nodes, 1], s=14, marker="s", color=colors["fixed_handle"], zorder=4,
                       label="fixed handle", gid="fixed handle")

    # Actuators at x, in their kinds' draw styles (_core.actuator_kinds(): label, closed, color; as
    # the pictures draw them): open ones (cables) as polylines with their "T = ..." tag above the
    # middle, closed ones (cavities) as translucent loops with "p = ..." at their centroid.
    kinds = {k["name"]: k for k in _core.actuator_kinds()}
    u = np.asarray(u, dtype=float).reshape(-1)
    slots = sim.actuator_controls
    shown = set()
    for a, (kind, pts, closed) in enumerate(sim.actuator_polylines(x)):
        pts = np.asarray(pts)
        info = kinds[kind]
        color = tuple(info["color"])
        legend_label = None if kind in shown else f"{kind}, {info['label']}"
        shown.add(kind)
        values = [float(u[k]) for k in slots[a] if k < len(u)]
        text = f"{info['label']} = " + ", ".join(f"{v:.3g}" for v in values) if values else None
        if closed:
            ax.add_patch(Polygon(pts, closed=True, facecolor=(*color, style["cavity_fill_alpha"]),
                                 edgecolor=color, linewidth=1.6, label=legend_label))
            if text is not None:
                _tag(ax, text, pts.mean(axis=0), 0.0, color, style)
        else:
            ax.plot(pts[:, 0], pts[:, 1], color=color, linewidth=2.0, marker="o", markersize=2.5,
                    solid_capstyle="round", label=legend_label)
            if text is not None:
                _tag(ax, text, _middle(pts), style["cable_label_offset"], color, style)

    # Features (green dots) and targets (red rings), with dashed correspondence lines.
    features = list(scene.features)
    if features:
        s = np.array([sum(w * x[n] for n, w in zip(f.nodes, f.weights)) for f in features])
        targets = getattr(result, "targets", None)
        targets = np.asarray(scene.targets if targets is None else targets, dtype=float).reshape(-1, 2)
        if len(targets) == len(s):
            ax.add_collection(LineCollection(np.stack([s, targets], axis=1), colors=[colors["correspondence"]],
                                             linestyles="dashed", linewidths=0.8))
            ax.scatter(targets[:, 0], targets[:, 1], marker="o", s=60, facecolors="none",
                       edgecolors=[colors["target"]], linewidths=1.6, zorder=5, label="targets")
        ax.scatter(s[:, 0], s[:, 1], s=24, color=colors["feature"], edgecolors=[colors["feature_outline"]],
                   linewidths=0.6, zorder=6, label="features")

    ax.set_aspect("equal", adjustable="datalim")  # keep the Axes' box, widen the data limits
    ax.autoscale_view()
    ax.margins(0.08)
    if title is not None:
        ax.set_title(title)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=7)
    return ax


def _middle(pts):
    """The point halfway along a polyline, by arc length."""
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    total = seg.sum()
    if not total > 0:
        return pts[0]
    walked = np.concatenate([[0.0], np.cumsum(seg)])
    k = min(int(np.searchsorted(walked, 0.5 * total, side="right")) - 1, len(seg) - 1)
    f = (0.5 * total - walked[k]) / seg[k] if seg[k] > 0 else 0.0
    return pts[k] + f * (pts[k + 1] - pts[k])


def _tag(ax, text, at, offset, color, style):
    """A label as the pictures draw it: a white box outlined in the actuator's color, the text in a
    darker shade of it, `offset` points above `at`."""
    shade = style["label_shade"]
    return ax.annotate(text, at, xytext=(0.0, offset), textcoords="offset points", ha="center", va="center",
                       fontsize=8, fontweight="bold", color=tuple(shade * c for c in color), zorder=7,
                       bbox=dict(boxstyle="square,pad=0.3", facecolor=(1.0, 1.0, 1.0, 0.88), edgecolor=color,
                                 linewidth=0.8), gid="actuator label")
