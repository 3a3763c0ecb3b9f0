"""Figures (matplotlib, Agg backend: no display needed)."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")
# Titles carry scenario and vehicle names: text is text, never mathtext ("$\\frac$" must not reach its parser).
matplotlib.rcParams["text.parse_math"] = False
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import patches  # noqa: E402

from .planning import KnownState, NodeKind  # noqa: E402
from .scenario.load import map_extent  # noqa: E402

# Axis units. The paper's examples are in SI (g = 9.81 m/s^2, M = 1 kg): lengths in m, time in s.
T_LABEL = "t [s]"
_CONTROL_UNITS = {"F_T": "N", "F_N": "N", "T": "N", "sigma": "rad", "epsilon": "rad"}


def control_label(name: str) -> str:
    """A control's axis label with its unit (the spherical models' u_i act through B: lambda' = B u, so they
    carry the units of the local state's rates, m/s^2 for v and rad/s for the angles)."""
    unit = _CONTROL_UNITS.get(name)
    return f"{name} [{unit}]" if unit else name  # via B: the title says so


def state_label(name: str) -> str:
    return f"{name} [m/s]" if name == "v" else f"{name} [rad]"


EXTREME_ASPECT = 4.0  # a 3-D view whose ranges differ more than this is drawn scaled (each axis at least a third
SCALED_FLOOR = 1.0 / 3.0  # of the longest), and says so


def _equal_3d(ax, pts: np.ndarray, extra: list | None = None) -> str:
    """Equal scale on x, y and z (a 3-D view that does not exaggerate any axis): limits at the data's
    bounding box, the box aspect its ranges. Where the ranges differ by more than EXTREME_ASPECT (fig. 14: 60 m
    by 2 m) equal scale would flatten the short axes to a line: each is then drawn at least SCALED_FLOOR of the
    longest. Returns "equal scale" or the note of the scaled view, for the title."""
    allp = np.vstack([pts[:, :3], *[np.atleast_2d(e)[:, :3] for e in (extra or []) if e is not None]])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    span = hi - lo
    big = float(max(span.max(), 1e-9))
    span = np.maximum(span, 0.05 * big)
    mid = 0.5 * (lo + hi)
    lo, hi = mid - 0.55 * span, mid + 0.55 * span
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    shown = span if big / float(span.min()) <= EXTREME_ASPECT else np.maximum(span, big * SCALED_FLOOR)
    ax.set_box_aspect(tuple(shown), zoom=0.82)
    _tidy_3d(ax, shown / float(shown.max()))
    if np.all(shown == span):
        return "equal scale"
    stretched = [f"{'xyz'[k]} x{shown[k] / span[k]:.3g}" for k in range(3) if shown[k] > span[k]]
    return "not to scale: " + ", ".join(stretched)


def _tidy_3d(ax, lengths: np.ndarray | None = None) -> None:
    """A 3-D axes' ticks few enough not to overlap (fewer on the axes drawn short), its labels clear of them."""
    from matplotlib.ticker import MaxNLocator

    lengths = np.ones(3) if lengths is None else lengths
    for axis, share in zip((ax.xaxis, ax.yaxis, ax.zaxis), lengths, strict=True):
        axis.set_major_locator(MaxNLocator(nbins=4 if share > 0.5 else 3 if share > 0.25 else 2))
    ax.tick_params(labelsize=7, pad=1)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.labelpad = 14


def _fit(t, width_px: float, renderer) -> bool:
    """Wrap a title's text into lines no wider than width_px, measured by the renderer; whether it changed."""
    import textwrap

    before = t.get_text()
    text = before.replace("\n", " ")
    t.set_text(text)
    chars = len(text)
    while t.get_window_extent(renderer).width > width_px and chars > 16:
        chars = int(chars * 0.9)
        t.set_text("\n".join(textwrap.wrap(text, chars)))
    return t.get_text() != before


def finish(fig) -> None:
    """Before a figure is written: every title wrapped to the width its axes will have (measured by the renderer;
    a suptitle to the figure's), then the layout tightened (2-D axes). No draw: the save draws it once."""
    flat = not any(ax.name == "3d" for ax in fig.axes)
    if flat:
        fig.tight_layout()  # where the axes go, before their titles are fitted to them
    r = fig.canvas.get_renderer()
    changed = False
    sup = getattr(fig, "_suptitle", None)
    if sup is not None and sup.get_text():
        changed |= _fit(sup, 0.95 * fig.bbox.width, r)
    for ax in fig.axes:
        if ax.title.get_text() and ax.get_visible():
            width = ax.get_position().width * fig.bbox.width
            if ax.get_axes_locator() is not None or any(
                    other.get_axes_locator() is not None for other in fig.axes if other is not ax):
                width *= 0.85  # a colour bar's divider takes its share of the axes at the draw
            changed |= _fit(ax.title, max(width, 160.0), r)
    if flat and changed:
        fig.tight_layout()


def _plain_log_ticks(axis) -> None:
    """Log-axis tick labels as plain text ("1e-08"): titles carry user text, so mathtext is off (text.parse_math),
    and matplotlib's log formatters write mathtext."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    def label(v: float, _pos: int) -> str:
        if not v > 0:
            return ""
        e = math.log10(v)
        return f"1e{round(e):d}" if abs(e - round(e)) < 1e-9 else ""

    axis.set_major_formatter(FuncFormatter(label))
    axis.set_minor_formatter(NullFormatter())


def _draw_obstacles_2d(ax, world, z: float | None = None) -> None:
    for ob in world.obstacles:
        style = {"facecolor": "0.35", "edgecolor": "black", "alpha": 0.85, "zorder": 3}
        if z is not None and ob.shape in ("box",) and not (ob.min[2] <= z <= ob.max[2]):
            continue
        if ob.shape == "box":
            ax.add_patch(patches.Rectangle(ob.min[:2], *(ob.max[:2] - ob.min[:2]), **style))
        elif ob.shape == "sphere":
            if z is not None and world.dims == 3:
                dz = z - ob.center[2]
                if abs(dz) >= ob.radius:
                    continue
                r = math.sqrt(ob.radius**2 - dz**2)
            else:
                r = ob.radius
            ax.add_patch(patches.Circle(ob.center[:2], r, **style))
        elif ob.shape == "cylinder":
            if z is not None and not (ob.z_min <= z <= ob.z_max):
                continue
            ax.add_patch(patches.Circle(ob.center[:2], ob.radius, **style))
        elif ob.shape in ("image", "map"):
            lo, hi = map_extent(ob, world)
            occ = ob.occupied
            if occ.ndim == 3:  # a voxel map: the layer at z (the middle one without z)
                zz = 0.5 * (lo[2] + hi[2]) if z is None else z
                if not lo[2] <= zz <= hi[2]:
                    continue
                occ = occ[min(occ.shape[0] - 1, int((zz - lo[2]) / (hi[2] - lo[2]) * occ.shape[0]))]
            elif z is not None and world.dims == 3 and not (lo[2] <= z <= hi[2]):
                continue
            rgba = np.zeros(occ.shape + (4,))
            rgba[occ] = (0.35, 0.35, 0.35, 0.9)
            im = ax.imshow(rgba, extent=(lo[0], hi[0], lo[1], hi[1]), origin="upper", zorder=3,
                           interpolation="nearest")
            yaw = ob.data.yaw if ob.shape == "map" else 0.0
            if yaw:  # a ROS map turned by its origin yaw about its origin
                from matplotlib.transforms import Affine2D

                im.set_transform(Affine2D().rotate_around(lo[0], lo[1], yaw) + ax.transData)


def _potential_panel(ax, plan, field_slice: np.ndarray, kind_slice: np.ndarray, xs, ys, title: str,
                     z: float | None = None, stream: bool = True) -> None:
    world = plan.scenario.world
    log10w = field_slice / math.log(10.0)
    masked = np.ma.masked_invalid(np.where(kind_slice == NodeKind.obstacle, np.nan, log10w))
    extent = (xs[0], xs[-1], ys[0], ys[-1])
    im = ax.imshow(masked.T, origin="lower", extent=extent, cmap="viridis", aspect="equal", interpolation="nearest")
    # the obstacle nodes as the planner marked them (inflated by the margin): every kind of shape, maps included
    blocked = np.zeros(kind_slice.shape + (4,))
    blocked[kind_slice == NodeKind.obstacle] = (0.55, 0.55, 0.55, 0.9)
    ax.imshow(np.transpose(blocked, (1, 0, 2)), origin="lower", extent=extent, aspect="equal",
              interpolation="nearest", zorder=1)
    from mpl_toolkits.axes_grid1 import make_axes_locatable

    cax = make_axes_locatable(ax).append_axes("right", size="4%", pad=0.12)  # exactly the map's height
    cb = plt.colorbar(im, cax=cax)
    cb.set_label("log10(1 - V)")
    finite = masked.compressed()
    if finite.size and finite.max() > finite.min():
        levels = np.linspace(finite.min(), finite.max(), 14)[1:-1]
        ax.contour(xs, ys, masked.T, levels=levels, colors="white", linewidths=0.5, alpha=0.7,
                   linestyles="solid")
    if stream:
        m = 48
        gx = np.linspace(xs[0], xs[-1], m)
        gy = np.linspace(ys[0], ys[-1], m)
        X, Y = np.meshgrid(gx, gy)
        pts = np.column_stack([X.ravel(), Y.ravel()])
        if plan.field.dims == 3:
            pts = np.column_stack([pts, np.full(len(pts), z)])
        d, ok = plan.field.direction(pts)
        U = np.where(ok, d[:, 0], 0.0).reshape(X.shape)
        W = np.where(ok, d[:, 1], 0.0).reshape(X.shape)
        if np.any(ok):
            ax.streamplot(gx, gy, U, W, color="white", linewidth=0.5, density=1.2, arrowsize=0.6, zorder=2)
    _draw_obstacles_2d(ax, world, z)
    spec = plan.field.spec
    if spec.type == "weighted":
        img = spec.fitness_image
        if img is not None:
            ax.imshow(img, extent=(world.lower[0], world.upper[0], world.lower[1], world.upper[1]), origin="upper",
                      cmap="gray", vmin=0, vmax=1, alpha=0.35, zorder=2, interpolation="nearest")
        for ob in spec.fitness_regions:
            value = ob.value
            if ob.shape == "box":
                ax.add_patch(patches.Rectangle(ob.min[:2], *(ob.max[:2] - ob.min[:2]), fill=False, ls="--",
                                               ec="magenta", lw=1.2, zorder=4))
                ax.text(*(0.5 * (ob.min[:2] + ob.max[:2])), f"beta = {value:g}", color="magenta", ha="center",
                        fontsize=8, zorder=5)
            else:
                ax.add_patch(patches.Circle(ob.center[:2], ob.radius, fill=False, ls="--", ec="magenta", lw=1.2,
                                            zorder=4))
    if spec.type == "directional":
        for ob in spec.regions:
            d = ob.direction / np.linalg.norm(ob.direction)
            if ob.shape == "box":
                lo, hi = ob.min[:2], ob.max[:2]
                ax.add_patch(patches.Rectangle(lo, *(hi - lo), fill=False, ls="--", ec="cyan", lw=1.2, zorder=4))
                c = 0.5 * (lo + hi)
            else:
                c = ob.center[:2]
                ax.add_patch(patches.Circle(c, ob.radius, fill=False, ls="--", ec="cyan", lw=1.2, zorder=4))
            ax.annotate("", xy=c + 0.4 * d[:2], xytext=c - 0.4 * d[:2],
                        arrowprops={"arrowstyle": "->", "color": "cyan", "lw": 2}, zorder=5)
    path = plan.path
    ax.plot(path[:, 0], path[:, 1], color="orangered", lw=2, zorder=4, label="path (eq. 2)")
    ax.plot(*path[0, :2], "o", color="orangered", mec="black", zorder=5, label="start")
    goal = plan.field.spec.goal
    ax.add_patch(patches.Circle(goal[:2], plan.field.goal_radius, facecolor="gold", edgecolor="black", zorder=5))
    ax.plot([], [], "o", color="gold", mec="black", label="goal")
    ax.set_xlim(world.lower[0], world.upper[0])
    ax.set_ylim(world.lower[1], world.upper[1])
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, fontsize=7)  # below: never on the map


def _box_edges(lo, hi):
    xs = [lo[0], hi[0]]
    ys = [lo[1], hi[1]]
    zs = [lo[2], hi[2]]
    for a in xs:
        for b in ys:
            yield [a, a], [b, b], zs
    for a in xs:
        for c in zs:
            yield [a, a], ys, [c, c]
    for b in ys:
        for c in zs:
            yield xs, [b, b], [c, c]


def draw_obstacles_3d(ax, world, z_span: tuple[float, float] = (0.0, 1.0)) -> None:
    """Obstacles as wireframes; those of a 2-D world as prisms over z_span."""
    flat = world.dims == 2
    for ob in world.obstacles:
        if ob.shape == "box":
            lo = np.append(ob.min, z_span[0]) if flat else ob.min
            hi = np.append(ob.max, z_span[1]) if flat else ob.max
            for e in _box_edges(lo, hi):
                ax.plot(*e, color="0.3", lw=0.8)
        elif ob.shape == "sphere" and flat:
            t = np.linspace(0, 2 * np.pi, 24)
            for zc in z_span:
                ax.plot(ob.center[0] + ob.radius * np.cos(t), ob.center[1] + ob.radius * np.sin(t), zc,
                        color="0.4", lw=0.8)
        elif ob.shape == "sphere":
            u, v = np.mgrid[0 : 2 * np.pi : 16j, 0 : np.pi : 9j]
            ax.plot_wireframe(ob.center[0] + ob.radius * np.cos(u) * np.sin(v),
                              ob.center[1] + ob.radius * np.sin(u) * np.sin(v),
                              ob.center[2] + ob.radius * np.cos(v), color="0.4", lw=0.5)
        elif ob.shape == "cylinder":
            t = np.linspace(0, 2 * np.pi, 24)
            for zc in (ob.z_min, ob.z_max):
                ax.plot(ob.center[0] + ob.radius * np.cos(t), ob.center[1] + ob.radius * np.sin(t), zc,
                        color="0.4", lw=0.8)
            for a in t[::4]:
                ax.plot([ob.center[0] + ob.radius * np.cos(a)] * 2, [ob.center[1] + ob.radius * np.sin(a)] * 2,
                        [ob.z_min, ob.z_max], color="0.4", lw=0.5)


def obstacle_surface(plan, max_points: int = 20000) -> np.ndarray:
    """Points (N x 3) on the surface of the obstacles as the planner marked them (obstacle nodes with a
    non-obstacle neighbour; the outer boundary of a closed world left out), thinned to at most max_points by
    keeping one node in s^3 blocks. The planner's own view of the world: every shape kind, maps included."""
    f = plan.field
    kind = f.kind
    obstacle = kind == NodeKind.obstacle
    if plan.settings.open_boundary is False:
        inner = np.zeros_like(obstacle)
        inner[1:-1, 1:-1, 1:-1] = True
        obstacle &= inner
    exposed = np.zeros_like(obstacle)
    for axis in range(3):
        for step in (1, -1):
            exposed |= obstacle & ~np.roll(obstacle, step, axis=axis)
    idx = np.argwhere(exposed)
    if len(idx) > max_points:
        s = int(np.ceil((len(idx) / max_points) ** (1.0 / 2.0)))  # a surface: points scale as s^-2
        _, keep = np.unique(idx // s, axis=0, return_index=True)
        idx = idx[np.sort(keep)]
    coords = f.node_coordinates()
    return np.column_stack([coords[k][idx[:, k]] for k in range(3)]) if len(idx) else np.zeros((0, 3))


def plan_figure(plan):
    """Potential contours, streamlines, obstacles and path; for 3-D, slices through start and goal and a 3-D view."""
    f = plan.field
    coords = f.node_coordinates()
    r = plan.result
    head = (f"{plan.scenario.title}: {r.status} - path length {r.path.length:.3g}, "
            f"flat cells {r.nodes.flat_cells}, "
            f"solve {r.timings.solve:.2g} s")
    if f.dims == 2:
        fig, ax = plt.subplots(figsize=(7.5, 6.5))
        eq = {"directional": "eq. (3)", "weighted": "eq. (4)"}.get(f.spec.type, "eq. (1)")
        _potential_panel(ax, plan, f.log_attraction, f.kind, coords[0], coords[1], f"harmonic potential, {eq}")
        fig.suptitle(head, fontsize=10)
        fig.tight_layout()
        return fig
    fig = plt.figure(figsize=(15, 5))
    zs = coords[2]
    for i, (label, z) in enumerate((("start", plan.path[0, 2]), ("goal", f.spec.goal[2]))):
        k = int(np.clip(round((z - zs[0]) / f.spacing), 0, len(zs) - 1))
        ax = fig.add_subplot(1, 3, i + 1)
        _potential_panel(ax, plan, f.log_attraction[:, :, k], f.kind[:, :, k], coords[0], coords[1],
                         f"slice z = {zs[k]:.3g} (through the {label})", z=zs[k])
    ax = fig.add_subplot(1, 3, 3, projection="3d")
    surface = obstacle_surface(plan)
    if len(surface):
        ax.scatter(*surface.T, s=6, color="slategray", alpha=0.4, depthshade=True, linewidths=0,
                   label="obstacle nodes (surface)")
    draw_obstacles_3d(ax, plan.scenario.world)
    p = plan.path
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="orangered", lw=2, label="path (eq. 2)")
    ax.scatter(*p[0], color="orangered", edgecolor="black", s=40, label="start")
    ax.scatter(*f.spec.goal, color="gold", edgecolor="black", s=60, label="goal")
    w = plan.scenario.world
    _equal_3d(ax, np.array([w.lower, w.upper], dtype=float))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0))
    ax.set_title("3-D path", fontsize=10)
    fig.suptitle(head, fontsize=10)
    fig.tight_layout()
    pos = ax.get_position()  # tight_layout leaves no room for a 3-D axes' z label: make it
    ax.set_position([pos.x0, pos.y0, pos.width * 0.86, pos.height])
    return fig


def _target_point(run):
    spec = run.setup.vehicle.field
    if spec.type == "attractor":
        return spec.target
    if getattr(spec, "goal", None) is not None:
        g = np.zeros(3)
        g[: len(spec.goal)] = spec.goal
        if len(spec.goal) == 2:
            g[2] = spec.altitude if spec.altitude is not None else run.setup.vehicle.position[2]
        return g
    return None


def _time_figure(t, series, ylabel: str, title: str):
    """One panel of curves against t: series is a list of (values, label, line style); t is one time axis for
    all, or a list of one per series."""
    many = len(series) > 4
    fig, ax = plt.subplots(figsize=(8.5 if many else 7, 4))
    times = t if isinstance(t, list) else [t] * len(series)
    for ti, (values, label, style, *colour) in zip(times, series, strict=True):  # an optional 4th: the colour
        ax.plot(ti, values, style, label=label, **({"color": colour[0]} if colour else {}))
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel(ylabel)
    if many:  # beside the axes: five curves and more leave no corner free
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    else:
        ax.legend()
    ax.grid(alpha=0.3)
    ax.set_title(title, fontsize=10)
    return fig


def attitude_figure(run, title: str):
    """A multirotor's attitude and thrust: commanded (and, from an external plant, actual) roll and pitch, the
    tilt against the cone the barrier holds, the thrust against its range."""
    m = run.setup.model
    names = list(m.control_names)
    u, t = run.control, run.t
    actual = run.result.actual
    r, p, tilt_max = m.tilt_cone
    fig, axes = plt.subplots(3, 1, figsize=(7, 6.4), sharex=True)
    for name, colour in (("roll", "tab:blue"), ("pitch", "tab:orange")):
        axes[0].plot(t, np.degrees(u[:, names.index(name)]), color=colour, lw=1.4, label=f"{name} commanded")
        if name in actual:
            axes[0].plot(t, np.degrees(actual[name]), "--", color=colour, lw=1.0, label=f"{name} actual")
    axes[0].set_ylabel("angle [deg]")
    tilt = np.degrees(np.arccos(np.clip(np.cos(u[:, r]) * np.cos(u[:, p]), -1, 1)))
    axes[1].plot(t, tilt, color="tab:green", lw=1.4, label="tilt commanded")
    if "roll" in actual:
        axes[1].plot(t, np.degrees(np.arccos(np.clip(np.cos(actual["roll"]) * np.cos(actual["pitch"]), -1, 1))),
                     "--", color="tab:green", lw=1.0, label="tilt actual")
    axes[1].axhline(np.degrees(tilt_max), color="crimson", lw=1, ls=":", label="tilt_max (the cone)")
    axes[1].set_ylabel("tilt [deg]")
    k = names.index("thrust")
    axes[2].plot(t, u[:, k], color="tab:purple", lw=1.4, label="thrust commanded")
    if "thrust" in actual:
        axes[2].plot(t, actual["thrust"], "--", color="tab:purple", lw=1.0, label="thrust actual")
    lo, hi = run.setup.controller.u_min[k], run.setup.controller.u_max[k]
    for b in (lo, hi):
        if np.isfinite(b):
            axes[2].axhline(b, color="crimson", lw=1, ls=":")
    axes[2].set_ylabel("thrust [m g]")
    axes[2].set_xlabel("t [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[0].set_title(f"{title} - attitude and thrust", fontsize=10)
    return fig


def run_figures(result):
    """The paper's figures for a run: 3-D trajectory, x/y/z, speed, orientation, controls, E_lambda and E_P."""
    figs = []
    sc = result.scenario
    for run in result.runs:
        t = run.t
        m = run.setup.model
        k = len(m.control_names)
        p, lam, u = run.position, run.local_state, run.control
        title = f"{sc.title}: {run.status}"

        fig = plt.figure(figsize=(7, 6))
        ax = fig.add_subplot(projection="3d")
        if sc.world is not None:
            draw_obstacles_3d(ax, sc.world, (float(p[:, 2].min()) - 0.25, float(p[:, 2].max()) + 0.25))
        if run.setup.plan is not None:
            ref = run.setup.plan.path
            z = np.full(len(ref), run.setup.vehicle.position[2]) if ref.shape[1] == 2 else ref[:, 2]
            ax.plot(ref[:, 0], ref[:, 1], z, "--", color="0.3", lw=1, label="kinematic path (eq. 2)")
        spec = run.setup.vehicle.field
        if spec.type == "line":
            q = spec.direction / np.linalg.norm(spec.direction)
            s = np.array([np.dot(p[0] - spec.point, q), np.dot(p[-1] - spec.point, q)])
            line = spec.point[None, :] + s[:, None] * q[None, :]
            ax.plot(line[:, 0], line[:, 1], line[:, 2], "--", color="0.3", lw=1, label="reference line")
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color="orangered", lw=1.8, label="trajectory")
        ax.scatter(*p[0], color="orangered", edgecolor="black", s=30, label="start")
        tgt = _target_point(run)
        if tgt is not None:
            ax.scatter(*tgt, color="gold", edgecolor="black", s=60, label="target")
        scale = _equal_3d(ax, p, [tgt])
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_zlabel("z [m]")
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, 1.0))
        ax.set_title(f"{title} - spatial trajectory ({scale})", fontsize=10)
        figs.append(("trajectory_3d.png", fig))
        figs.append(("projections.png", _projections(run, title, tgt)))

        plan = run.setup.plan
        if plan is not None and plan.field.dims == 2:
            fig, ax = plt.subplots(figsize=(7.5, 6.5))
            f = plan.field
            coords = f.node_coordinates()
            _potential_panel(ax, plan, f.log_attraction, f.kind, coords[0], coords[1],
                             "dynamic (solid) and kinematic (eq. 2) paths", stream=False)
            ax.plot(p[:, 0], p[:, 1], color="deepskyblue", lw=1.8, zorder=6, label="trajectory (dynamic)")
            _world_box(ax, sc.world, p)
            wind_arrows(ax, run)
            dev = run.summary_fields.get("field", {}).get("kinematic_deviation") if run.summary_fields else None
            if sc.sensing is not None:
                # the field drawn is the full-knowledge one; the vehicle flew on what it had seen (known-map.png)
                ax.set_title(f"{title}: flown over the field with every obstacle known (seen only in flight: "
                             "known-map.png)", fontsize=9)
            elif dev:
                ax.set_title(f"{title}: deviation from the kinematic path max {dev['max']:.3g}, "
                             f"mean {dev['mean']:.3g}", fontsize=9)
            ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.15), ncol=3, fontsize=7)  # below: never on the map
            fig.tight_layout()
            figs.append(("trajectory_xy.png", fig))

        speed = run.speed
        figs.append(("position.png", _time_figure(t, [(p[:, i], name, "-") for i, name in enumerate("xyz")],
                                                  "position [m]", f"{title} - x, y, z")))
        ref_speed = np.linalg.norm(run.reference_velocity, axis=1)
        speed_series = [(speed, "|P'| = |G(lambda)|", ":"), (ref_speed, "|P_r'| (reference)", "--")]
        if m.speed_index >= 0:
            s = m.speed_index
            speed_series.insert(0, (lam[:, s], f"{m.state_names[s]} (the speed state, signed)", "-"))
        figs.append(("speed.png", _time_figure(t, speed_series, "speed [m/s]", f"{title} - speed")))
        if m.tilt_cone is not None:
            figs.append(("attitude.png", attitude_figure(run, title)))
        else:
            figs.append(("orientation.png", _time_figure(
                t, [(lam[:, i], name, "-") for i, name in enumerate(m.state_names[1:], start=1)], "angle [rad]",
                f"{title} - orientation")))

        fig, axes = plt.subplots(k, 1, figsize=(7, 1.9 * k + 1), sharex=True, squeeze=False)
        bounded = False
        applied = run.noise is not None
        free = run.unconstrained  # [simulation] compare_unconstrained: the same flight without the box
        for i, name in enumerate(m.control_names):
            a = axes[i, 0]
            if applied:
                a.plot(t, run.applied_control[:, i], lw=0.6, color="0.6", label="u + n (applied)")
            if free is not None:
                a.plot(free.t, free.control[:, i], ":", lw=1.1, color="C1", label="u without bounds")
            a.plot(t, u[:, i], lw=1, color="C0", label="u (commanded)")
            for j, bound in enumerate((run.setup.u_min[i], run.setup.u_max[i])):
                if np.isfinite(bound):
                    bounded = True
                    a.axhline(bound, color="red", ls="--", lw=0.8, label="bound" if j == 0 or
                              not np.isfinite(run.setup.u_min[i]) else None)
            a.set_ylabel(control_label(name), fontsize=7)
            a.grid(alpha=0.3)
            if i == 0 or applied:
                a.legend(fontsize=6, loc="best")
        axes[-1, 0].set_xlabel(T_LABEL)
        note = " (bounds dashed)" if bounded else ""
        note += "; grey: u + n applied (fig. 42)" if applied else ""
        if free is not None:
            note += f"; dotted: without bounds ({free.status}, final distance {free.result.distance[-1]:.3g})"
        if any(_CONTROL_UNITS.get(n) is None for n in m.control_names):
            note += "; u_i act through B (units of lambda's rates)"
        axes[0, 0].set_title(f"{title} - controls{note}", fontsize=9)
        figs.append(("controls.png", fig))

        rates = np.array([m.local_dynamics(lam[j], run.applied_control[j]) for j in range(len(t))])
        series = [(rates[:, i], f"{name}' = F_{name}", "-", f"C{i}") for i, name in enumerate(m.state_names)]
        times: list | np.ndarray = t
        if free is not None:
            fr = np.array([m.local_dynamics(free.local_state[j], free.applied_control[j]) for j in range(len(free.t))])
            series += [(fr[:, i], f"{name}' without bounds", ":", f"C{i}") for i, name in enumerate(m.state_names)]
            times = [t] * len(m.state_names) + [free.t] * len(m.state_names)
        figs.append(("actuation.png", _time_figure(
            times, series, "local rates F(lambda, u) [m/s^2, rad/s]",
            f"{title} - actuation F(lambda, u) (B u for the spherical model, fig. 33)")))

        fig, ax = plt.subplots(figsize=(7, 4))
        floor = 1e-300
        ax.semilogy(t, np.maximum(run.result.e_lambda, floor), label="E_lambda, eq. (20) [(m/s^2, rad/s)^2]")
        ax.semilogy(t, np.maximum(run.result.e_p, floor), label="E_P, eq. (27) [m^2/s^2]")
        _plain_log_ticks(ax.yaxis)
        ax.set_xlabel(T_LABEL)
        ax.set_ylabel("squared error")
        ax.legend()
        ax.grid(alpha=0.3)
        ax.set_title(f"{title} - velocity errors", fontsize=10)
        figs.append(("errors.png", fig))
        if run.wind is not None:
            figs.append(("wind.png", wind_figure(run, title)))
    figs.append(("cross_track.png", cross_track_figure(result)))
    return figs


def cross_track_figure(result):
    """cross_track.png: each vehicle's distance to the path its field describes (cross_track.py), over time. More
    than three vehicles: a colour map, the legend outside the axes."""
    from .cross_track import cross_track

    runs = list(result.runs)
    fig, ax = plt.subplots(figsize=(7.5 if len(runs) > 3 else 7, 4))
    colours = vehicle_colours(len(runs))
    what = set()
    worst = 0.0
    for r, c in zip(runs, colours, strict=True):
        d, label = cross_track(r)
        what.add(label)
        worst = max(worst, float(np.max(d)))
        name = f"{r.setup.vehicle.name}: " if result.multi else ""
        ax.plot(r.t, d, lw=1.2, color=c, label=f"{name}max {np.max(d):.3g}, final {d[-1]:.3g} m")
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel("cross-track error [m]")
    ax.grid(alpha=0.3)
    if len(runs) > 3:
        ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    else:
        ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{result.scenario.title}: distance to {' / '.join(sorted(what))}", fontsize=9)
    fig.tight_layout()
    return fig


def _world_box(ax, world, p: np.ndarray) -> None:
    """The world's box drawn, and the limits widened to the whole trajectory (a vehicle that left the world is
    seen leaving it)."""
    lo, hi = np.asarray(world.lower[:2], dtype=float), np.asarray(world.upper[:2], dtype=float)
    ax.add_patch(patches.Rectangle(lo, *(hi - lo), fill=False, ls="--", ec="black", lw=1.2, zorder=7,
                                   label="world box"))
    a, b = np.minimum(lo, p[:, :2].min(axis=0)), np.maximum(hi, p[:, :2].max(axis=0))
    if np.any(a < lo) or np.any(b > hi):
        pad = 0.03 * float(max(b - a))
        ax.set_xlim(a[0] - pad, b[0] + pad)
        ax.set_ylim(a[1] - pad, b[1] + pad)


def wind_arrows(ax, run, z: float | None = None) -> None:
    """The known wind on a top view: a coarse lattice of arrows over the axes' extent where it varies in space, one
    arrow in the corner for a uniform mean; labelled with the largest speed."""
    field = run.setup.simulation.wind
    if field is None:
        return
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    z = float(run.position[0, 2]) if z is None else z
    top = float(field.max_known_speed())
    if top == 0.0:
        return
    if field.has_spatial:
        xs, ys = np.linspace(x0, x1, 16)[1:-1], np.linspace(y0, y1, 12)[1:-1]
        gx, gy = np.meshgrid(xs, ys)
        pts = np.column_stack([gx.ravel(), gy.ravel(), np.full(gx.size, z)])
        pts = pts[~_in_obstacle(run, pts)]  # no wind drawn inside a wall
        if not len(pts):
            return
        w = run.known_wind(pts)
        ax.quiver(pts[:, 0], pts[:, 1], w[:, 0], w[:, 1], color="white", edgecolor="black", linewidth=0.4,
                  alpha=0.9, zorder=5, width=0.003, scale=top * 18, label=f"wind (known), max {top:.3g} m/s")
    else:
        w = field.mean
        size = 0.12 * max(x1 - x0, y1 - y0)
        h = np.hypot(w[0], w[1])
        if h == 0:
            return
        cx, cy = x0 + 0.12 * (x1 - x0), y0 + 0.12 * (y1 - y0)
        ax.annotate("", xy=(cx + size * w[0] / h, cy + size * w[1] / h), xytext=(cx, cy), zorder=6,
                    arrowprops={"arrowstyle": "-|>", "color": "steelblue", "lw": 2})
        ax.text(cx, cy, f"wind {top:.3g}", fontsize=7, color="steelblue", va="top")


def _in_obstacle(run, pts: np.ndarray) -> np.ndarray:
    """Whether each point's nearest planner node is an obstacle node (no plan: none are)."""
    plan = run.setup.plan
    if plan is None:
        return np.zeros(len(pts), dtype=bool)
    f = plan.field
    kind = np.asarray(f.kind)
    lo = np.asarray(f.lower, dtype=float)[: kind.ndim]
    idx = np.rint((pts[:, : kind.ndim] - lo) / float(f.spacing)).astype(int)
    idx = np.clip(idx, 0, np.array(kind.shape) - 1)
    return kind[tuple(idx.T)] == NodeKind.obstacle


def wind_figure(run, title: str):
    """The wind the vehicle met against time (gusts included), its components and magnitude."""
    w = run.wind
    t = run.t
    series = [(w[:, i], f"w_{a}", "-") for i, a in enumerate("xyz")]
    series.append((np.linalg.norm(w, axis=1), "|w|", "k:"))
    return _time_figure(t, series, "wind [m/s]", f"{title} - wind met (P' = G + w)")


def _projections(run, title: str, target) -> object:
    """The trajectory on the x-y, x-z and y-z planes, equal scale (figs. 34 and 44), with the reference path
    (kinematic path or line) and the target."""
    p = run.position
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
    ref = None
    if run.setup.plan is not None:
        ref = run.setup.plan.path
        if ref.shape[1] == 2:
            ref = np.column_stack([ref, np.full(len(ref), run.setup.vehicle.position[2])])
    for ax, (i, j) in zip(axes, ((0, 1), (0, 2), (1, 2)), strict=True):
        a, b = "xyz"[i], "xyz"[j]
        if ref is not None:
            ax.plot(ref[:, i], ref[:, j], "--", color="0.3", lw=1, label="kinematic path (eq. 2)")
        world = run.scenario.world
        if world is not None and max(i, j) < world.dims:
            lo, hi = world.lower, world.upper
            ax.add_patch(patches.Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], fill=False, ls="--",
                                           ec="0.4", lw=1, label="world box"))
        ax.plot(p[:, i], p[:, j], color="orangered", lw=1.5, label="trajectory")
        ax.plot(p[0, i], p[0, j], "o", color="orangered", mec="black", label="start")
        if target is not None:
            ax.plot(target[i], target[j], "*", color="gold", mec="black", ms=12, label="target")
        ax.set_xlabel(f"{a} [m]")
        ax.set_ylabel(f"{b} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.set_title(f"{a}-{b} projection", fontsize=10)
    wind_arrows(axes[0], run)
    axes[0].legend(fontsize=7)
    fig.suptitle(f"{title} - projections (equal scale)", fontsize=10)
    return fig


def vehicle_colours(n: int) -> list:
    """Distinct colours for n vehicles: matplotlib's first three, or for more a colour map (no colour repeats)."""
    if n <= 3:
        return [f"C{i}" for i in range(n)]
    return list(plt.cm.turbo(np.linspace(0.05, 0.95, n)))


def _outside_legend(ax, n_entries: int) -> None:
    """A legend beside the axes, right of the data (several vehicles: it never covers a trajectory)."""
    ax.legend(fontsize=7 if n_entries <= 12 else 6, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              borderaxespad=0.0, ncol=1 if n_entries <= 16 else 2)


def encounter_figure(result):
    """Top view of several vehicles: trajectories, the closest approach of all pairs (both positions with their
    radius, the line between them, the separation and the time), starts and targets; the legend beside the axes."""
    sc = result.scenario
    runs = list(result.runs)
    fig, ax = plt.subplots(figsize=(10.5, 6.5))
    if sc.world is not None:
        _draw_obstacles_2d(ax, sc.world)
    colors = {}
    for r, c in zip(runs, vehicle_colours(len(runs)), strict=True):
        p = r.position
        name = r.setup.vehicle.name
        tag = "avoids" if r.setup.vehicle.avoid else "non-cooperative"
        ax.plot(p[:, 0], p[:, 1], lw=1.5, color=c, label=f"{name} ({tag}): {r.status}")
        colors[name] = c
        ax.plot(p[0, 0], p[0, 1], "o", color=c, mec="black")
        tgt = _target_point(r)
        if tgt is not None:
            ax.plot(tgt[0], tgt[1], "*", color=c, ms=12, mec="black")
    rows = len(result.t)
    worst = _closest_pair(result)
    if worst is not None:
        d, k, j, a, b = worst
        by_name = {r.setup.vehicle.name: r for r in runs}
        ra, rb = by_name[a], by_name[b]
        pa = ra.position[min(j, len(ra.t) - 1)]
        pb = rb.position[min(j, len(rb.t) - 1)]
        for run, pos in ((ra, pa), (rb, pb)):
            ax.add_patch(patches.Circle(pos[:2], run.setup.vehicle.radius, fill=False, ls="--",
                                        ec=colors[run.setup.vehicle.name], lw=1.2))
        ax.plot([pa[0], pb[0]], [pa[1], pb[1]], "k:", lw=1,
                label=f"closest approach {a}-{b}: {d:.3g} at t = {result.t[min(j, rows - 1)]:.3g} "
                      f"(radii sum {ra.setup.vehicle.radius + rb.setup.vehicle.radius:.3g}; dashed: radii)")
    ax.plot([], [], "o", color="0.5", mec="black", label="starts")
    ax.plot([], [], "*", color="0.5", mec="black", ms=10, label="targets")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    _outside_legend(ax, len(runs) + 3)
    ax.set_title(f"{sc.title}: top view of the encounter", fontsize=10)
    return fig


def _closest_pair(result):
    """(least separation, pair index, row, a, b) over every pair and time; None without pairs."""
    worst = None
    for k, (a, b) in enumerate(result.pairs):
        j = int(np.argmin(result.separation[:, k]))
        d = float(result.separation[j, k])
        if worst is None or d < worst[0]:
            worst = (d, k, j, a, b)
    return worst


def multi_figures(result):
    """Several vehicles: all trajectories (fig. 21), the distances between them (fig. 22), speeds (figs. 23-24).
    More than three vehicles: a colour map, legends beside the axes, and the closest pair and the least separation
    of all pairs in place of every pair."""
    sc = result.scenario
    runs = list(result.runs)
    colours = vehicle_colours(len(runs))
    figs = []
    fig = plt.figure(figsize=(9.5, 6))
    ax = fig.add_subplot(projection="3d")
    allp = np.vstack([r.position for r in runs])
    if sc.world is not None:
        draw_obstacles_3d(ax, sc.world, (float(allp[:, 2].min()) - 0.25, float(allp[:, 2].max()) + 0.25))
    for r, c in zip(runs, colours, strict=True):
        p = r.position
        name = r.setup.vehicle.name
        tag = "avoids" if r.setup.vehicle.avoid else "non-cooperative"
        ax.plot(p[:, 0], p[:, 1], p[:, 2], lw=1.8, color=c, label=f"{name} ({tag}): {r.status}")
        ax.scatter(*p[0], color=c, edgecolor="black", s=30)
        tgt = _target_point(r)
        if tgt is not None:
            ax.scatter(*tgt, color=c, marker="*", s=120, edgecolor="black")
    scale = _equal_3d(ax, allp)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.scatter([], [], [], color="0.5", edgecolor="black", s=30, label="starts")
    ax.scatter([], [], [], color="0.5", marker="*", s=120, edgecolor="black", label="targets")
    ax.legend(fontsize=7 if len(runs) <= 12 else 6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    ax.set_position([0.04, 0.02, 0.62, 0.9])
    ax.set_title(f"{sc.title}: trajectories ({scale})", fontsize=10)
    figs.append(("trajectories_3d.png", fig))
    figs.append(("encounter_xy.png", encounter_figure(result)))

    radii = {r.setup.vehicle.name: r.setup.vehicle.radius for r in runs}
    fig, ax = plt.subplots(figsize=(9 if len(result.pairs) > 3 else 7, 4))
    if len(result.pairs) <= 3:
        for k, (a, b) in enumerate(result.pairs):
            ax.plot(result.t, result.separation[:, k], color=f"C{k}", label=f"|P_{a} - P_{b}|")
            ax.axhline(radii[a] + radii[b], color=f"C{k}", ls="--", lw=0.8, label=f"radii sum {a}-{b}")
        what = "distance between the vehicles (dashed: sum of radii)"
    else:
        least = np.min(result.separation, axis=1)
        ax.plot(result.t, least, color="black", lw=1.4, label=f"least over all {len(result.pairs)} pairs")
        d, k, j, a, b = _closest_pair(result)
        ax.plot(result.t, result.separation[:, k], color="crimson", lw=1.0, ls="-.",
                label=f"closest pair {a}-{b}: {d:.3g} at t = {result.t[j]:.3g}")
        ax.axhline(radii[a] + radii[b], color="crimson", ls="--", lw=0.8, label=f"radii sum {a}-{b}")
        smallest = min(radii[x] + radii[y] for x, y in result.pairs)
        if smallest < radii[a] + radii[b]:
            ax.axhline(smallest, color="0.4", ls=":", lw=0.8, label="smallest radii sum of any pair")
        what = "least separation and the closest pair"
    ax.set_xlabel(T_LABEL)
    ax.set_ylabel("distance [m]")
    ax.grid(alpha=0.3)
    _outside_legend(ax, 4)
    ax.set_title(f"{sc.title}: {what}", fontsize=10)
    figs.append(("separation.png", fig))

    signed = all(r.setup.model.speed_index >= 0 for r in runs)  # a speed state: its signed value above |P'|
    fig, axes = plt.subplots(2 if signed else 1, 1, figsize=(9 if len(runs) > 3 else 7.5, 6 if signed else 4),
                             sharex=True, squeeze=False)
    axes = axes[:, 0]
    for r, c in zip(runs, colours, strict=True):
        if signed:
            axes[0].plot(r.t, r.local_state[:, r.setup.model.speed_index], color=c, lw=1.2,
                         label=r.setup.vehicle.name)
        axes[-1].plot(r.t, r.speed, color=c, lw=1.2, label=r.setup.vehicle.name)
    if signed:
        m = runs[0].setup.model
        axes[0].set_ylabel(f"{m.state_names[m.speed_index]} (signed) [m/s]")
    axes[-1].set_ylabel("|P'| [m/s]")
    axes[1].set_xlabel(T_LABEL)
    for a in axes:
        a.grid(alpha=0.3)
    _outside_legend(axes[0], len(runs))
    axes[0].set_title(f"{sc.title}: speeds (figs. 23-24)", fontsize=10)
    figs.append(("speeds.png", fig))
    figs.append(("cross_track.png", cross_track_figure(result)))
    return figs


_KNOWN_COLOURS = {"unseen": (0.80, 0.80, 0.80), "unseen obstacle": (0.62, 0.62, 0.66), "free": (1.0, 1.0, 1.0),
                  "occupied": (0.1, 0.1, 0.1)}


def known_image(km, t: float | None = None) -> tuple[np.ndarray, list[float]]:
    """An RGB top view of a known map (at time t: the nodes seen by then; None: at the end) and its extent. In 3-D
    a column is occupied where any of its seen nodes is, free where all its seen nodes are free."""
    g = km.grid
    seen_at = np.asarray(km.seen_time)
    state = np.asarray(km.state).copy()
    if t is not None:
        state[(seen_at < 0) | (seen_at > t)] = KnownState.unseen
    truth = np.asarray(km.truth).astype(bool)
    if g.dims == 3:
        occ = (state == KnownState.seen_occupied).any(axis=2)
        seen = (state != KnownState.unseen).any(axis=2)
        truth = truth.any(axis=2)
        flat = np.where(occ, KnownState.seen_occupied, np.where(seen, KnownState.seen_free, KnownState.unseen))
    else:
        flat = state
    rgb = np.empty((*flat.shape, 3))
    rgb[...] = _KNOWN_COLOURS["unseen"]
    rgb[(flat == KnownState.unseen) & truth] = _KNOWN_COLOURS["unseen obstacle"]
    rgb[flat == KnownState.seen_free] = _KNOWN_COLOURS["free"]
    rgb[flat == KnownState.seen_occupied] = _KNOWN_COLOURS["occupied"]
    h = g.spacing
    extent = [g.lower[0] - h / 2, g.upper[0] + h / 2, g.lower[1] - h / 2, g.upper[1] + h / 2]
    return np.transpose(rgb, (1, 0, 2)), extent


def known_map_figures(result):
    """known-map.png (known-map-NAME.png per vehicle when each has its own map): what was seen (free white,
    occupied black, unseen grey, obstacles never seen darker grey), the flown path, and kinematic paths replanned
    at a few moments."""
    sc = result.scenario
    runs = result.runs
    groups = [runs] if sc.sensing.share or not result.multi else [[r] for r in runs]
    figs = []
    for group in groups:
        km = group[0].sensing.known_map
        fig, ax = plt.subplots(figsize=(9.5, 6.5))
        img, extent = known_image(km)
        ax.imshow(img, origin="lower", extent=extent, interpolation="nearest", zorder=0)
        colours = plt.cm.viridis(np.linspace(0.1, 0.9, 4))
        for r in group:
            rec = r.sensing
            paths = rec.paths
            pick = [paths[k] for k in np.unique(np.linspace(0, len(paths) - 1, min(4, len(paths))).astype(int))]
            for (t, pts), c in zip(pick, colours, strict=False):
                ax.plot(pts[:, 0], pts[:, 1], "--", color=c, lw=1.1, zorder=3, label=f"replanned at t = {t:.3g}")
                ax.plot(pts[0, 0], pts[0, 1], "o", color=c, ms=4, zorder=4)
            p = r.position
            from matplotlib.collections import LineCollection

            # the flown path coloured by time: the order in which the vehicle explored
            seg = np.stack([p[:-1, :2], p[1:, :2]], axis=1)
            lc = LineCollection(seg, cmap="plasma", norm=plt.Normalize(0.0, float(result.t[-1])), lw=2.2, zorder=5)
            lc.set_array(0.5 * (r.t[:-1] + r.t[1:]))
            ax.add_collection(lc)
            ax.plot([], [], color=plt.cm.plasma(0.6), lw=2.2,
                    label=f"flown{' (' + r.setup.vehicle.name + ')' if result.multi else ''}, coloured by time")
            ax.plot(p[0, 0], p[0, 1], "o", color=plt.cm.plasma(0.0), mec="black", zorder=6)
            tgt = _target_point(r)
            if tgt is not None:
                ax.plot(tgt[0], tgt[1], "*", color="gold", mec="black", ms=13, zorder=6)
        s = group[0].sensing.summary()
        ax.set_title(f"{sc.title}: known map at the end - {100 * s['known_fraction']:.1f}% of the grid seen, "
                     f"{s['replans']} replans", fontsize=9)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal")
        handles = [patches.Patch(facecolor=_KNOWN_COLOURS[k], edgecolor="0.4", lw=0.5, label=k) for k in _KNOWN_COLOURS]
        # beside the map, not on it: a map is full to its corners, where starts and goals often are
        ax.legend(handles=ax.get_legend_handles_labels()[0] + handles, fontsize=7, loc="upper left",
                  bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
        fig.colorbar(lc, ax=ax, orientation="horizontal", fraction=0.05, pad=0.1, label="t [s] along the flown path")
        fig.tight_layout()
        name = "known-map.png" if len(groups) == 1 else f"known-map-{group[0].setup.vehicle.name}.png"
        figs.append((name, fig))
    return figs


def animation(result, frames: int = 120):
    """A top view (x-y) of the run as a matplotlib animation: trajectories growing, vehicles as markers (with
    their radius for several vehicles). Returns (figure, animation); outputs.write_animation writes it."""
    from matplotlib.animation import FuncAnimation

    sc = result.scenario
    runs = result.runs
    t = max((r.t for r in runs), key=len)
    idx = np.unique(np.linspace(0, len(t) - 1, min(frames, len(t))).astype(int))
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    known = runs[0].sensing.known_map if sc.sensing is not None else None
    backdrop = None
    if known is not None:  # the map filling in (the first vehicle's, or the shared one)
        img, extent = known_image(known, float(t[0]))
        backdrop = ax.imshow(img, origin="lower", extent=extent, interpolation="nearest", zorder=0)
    elif sc.world is not None:
        _draw_obstacles_2d(ax, sc.world)
    allp = np.vstack([r.position[:, :2] for r in runs])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    if sc.world is not None:
        lo = np.minimum(lo, sc.world.lower[:2])
        hi = np.maximum(hi, sc.world.upper[:2])
    pad = 0.05 * max(hi - lo)
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    lines, dots, rings = [], [], []
    for r in runs:
        (line,) = ax.plot([], [], lw=1.6, label=r.setup.vehicle.name)
        (dot,) = ax.plot([], [], "o", color=line.get_color(), mec="black")
        lines.append(line)
        dots.append(dot)
        ring = patches.Circle((0, 0), r.setup.vehicle.radius, fill=False, ec=line.get_color(), ls="--") \
            if len(runs) > 1 else None
        if ring is not None:
            ax.add_patch(ring)
        rings.append(ring)
        tgt = _target_point(r)
        if tgt is not None:
            ax.plot(tgt[0], tgt[1], "*", color=line.get_color(), ms=12, mec="black")
    title = ax.set_title("")
    ax.legend(loc="upper right", fontsize=8)

    def draw(k):
        j = idx[k]
        for r, line, dot, ring in zip(runs, lines, dots, rings, strict=True):
            jj = min(j, len(r.t) - 1)
            p = r.position[: jj + 1, :2]
            line.set_data(p[:, 0], p[:, 1])
            dot.set_data([p[-1, 0]], [p[-1, 1]])
            if ring is not None:
                ring.center = (p[-1, 0], p[-1, 1])
        title.set_text(f"{sc.title}: t = {t[j]:.2f}")
        if backdrop is not None:
            backdrop.set_data(known_image(known, float(t[j]))[0])
        return [*lines, *dots, title]

    return fig, FuncAnimation(fig, draw, frames=len(idx), blit=False)
