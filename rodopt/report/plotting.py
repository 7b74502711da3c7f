"""Figures of equilibria, convergence tables and speed/accuracy studies (branches:
``rodopt.report.branch_plot``, re-exported here).

matplotlib is imported inside the functions, so that solving never pays for it, and
pyplot is never touched: every figure is a ``matplotlib.figure.Figure`` on its own Agg
canvas.  This works headless and leaves the user's backend (and pyplot's figure
registry) alone; in a notebook, display the returned figure with ``display(fig)``.

Every function returns the ``Figure`` and, if ``path`` is given, also writes it
atomically (temporary file in the same directory, then ``os.replace``); the format
follows the file suffix (``.png`` by default, ``.pdf``, ``.svg`` ...).
"""
from __future__ import annotations

import math
import zlib
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

from .branch_plot import plot_branch
from .figure import new_figure, save_figure

__all__ = ["plot_result", "plot_convergence", "plot_branch", "plot_speed_vs_error", "series_styles"]

#: frames are drawn at about this many evenly spaced edges
FRAME_COUNT = 12
D2_COLOR, D3_COLOR = "tab:red", "tab:green"
ROD_COLOR, REF_COLOR = "tab:blue", "0.25"


def _is_problem(obj) -> bool:
    return hasattr(obj, "reference") and hasattr(obj, "scene") and hasattr(obj, "solve")


# ---------------------------------------------------------------------------- equilibrium

def _frame_edges(N: int, frames_every: Optional[int]) -> np.ndarray:
    if frames_every is None:
        return np.unique(np.rint(np.linspace(0, N - 1, min(FRAME_COUNT, N))).astype(int))
    if isinstance(frames_every, bool) or not isinstance(frames_every, (int, np.integer)) \
            or frames_every < 0:
        raise ValueError(f"frames_every must be a non-negative integer (0: no frames), "
                         f"got {frames_every!r}")
    if frames_every == 0:
        return np.zeros(0, int)
    return np.arange(frames_every // 2, N, frames_every)


def _support_markers(scene) -> list:
    """(end index 0 | -1, marker, label) for each end support."""
    from rodopt.scene import Clamp, Pin
    out = []
    for idx, name in ((0, "start"), (-1, "end")):
        s = getattr(scene, name, None)
        if isinstance(s, Clamp):
            out.append((idx, "s", "clamp"))
        elif isinstance(s, Pin):
            out.append((idx, "^", "pin"))
    return out


def _title_lines(result, problem, title, cmp) -> list[str]:
    name = title or (problem.name if problem is not None else "rodopt equilibrium")
    lines = [f"{name}   (N = {result.N}, {result.stats.model} model)"]
    verdict = result.stability.verdict
    lines.append(f"E = {result.energy:.10g}   status: {result.status}   stability: {verdict}")
    if cmp is not None:
        lines.append(f"vs reference: shape {cmp.shape_error:.2e}, energy {cmp.energy_error:.2e}, "
                     f"tip {cmp.tip_error:.2e}")
    return lines


def plot_result(result, reference=None, path=None, frames_every: Optional[int] = None,
                title: Optional[str] = None):
    """The equilibrium, its material frames and the continuum reference.

    Planar results (all ``z ≈ 0``) are drawn in the x–y plane with equal aspect, others
    in 3D with nearly equal aspect.  Short ``d2`` (red) and ``d3`` (green) segments are
    drawn from the midpoints of about 12 evenly spaced edges; in 2D a director normal to
    the plane is marked ⊙ (towards +z) or ⊗ (towards −z).  The reference (dashed) is
    ``reference.shape(linspace(0, L, 400))``.  The title gives the problem, N, the model,
    the energy, the status, the stability verdict and the errors against the reference.

    Parameters
    ----------
    result : Result
    reference : continuum reference or Problem, optional
        Anything with ``shape(s)``, ``energy`` and ``tip`` (``rodopt.references``), or a
        ``rodopt.problems.Problem`` (its name goes in the title, its reference is drawn).
    path : str or path-like, optional
        Write the figure there (format from the suffix).
    frames_every : int, optional
        Draw the frame at every ``frames_every``-th edge instead (0: no frames).
    title : str, optional
        First title line (default: the problem name).

    Returns
    -------
    matplotlib.figure.Figure
    """
    problem = None
    if reference is not None and _is_problem(reference):
        problem, reference = reference, reference.reference
    X = np.asarray(result.positions, float)
    F = np.asarray(result.frames, float)
    L = float(result.scene.rod.length)
    N = F.shape[0]
    ref = None
    cmp = None
    if reference is not None:
        ref = np.asarray(reference.shape(np.linspace(0.0, L, 400)), float)
        from rodopt.problems.compare import compare
        cmp = compare(result, reference)
    pts = X if ref is None else np.vstack([X, ref])
    finite = pts[np.all(np.isfinite(pts), axis=1)]
    planar = finite.size == 0 or bool(np.all(np.abs(finite[:, 2]) <= 1e-9 * L))
    span = np.ptp(finite, axis=0) if finite.size else np.ones(3)
    a = 0.06 * max(float(span.max()), 0.25 * L)     # length of the director segments
    edges = _frame_edges(N, frames_every)
    M = 0.5 * (X[edges] + X[edges + 1])

    fig = new_figure()
    rest = rest_shape(result.scene, N)
    contact = getattr(result, "contact", None)
    if planar:
        ax = fig.add_subplot()
        _draw_planar(ax, X, ref, M, F[edges], a, N)
        if rest is not None:
            ax.plot(rest[:, 0], rest[:, 1], "-", color=ROD_COLOR, lw=1.2, alpha=0.3, label="rest shape")
        _draw_obstacles_planar(ax, result.scene, X)
    else:
        ax = fig.add_subplot(projection="3d")
        _draw_spatial(ax, X, ref, M, F[edges], a, N, finite)
        if rest is not None:
            ax.plot(rest[:, 0], rest[:, 1], rest[:, 2], "-", color=ROD_COLOR, lw=1.2, alpha=0.3,
                    label="rest shape")
    if contact is not None:
        _draw_contact(ax, X, contact, a, planar)
    for idx, marker, label in _support_markers(result.scene):
        p = X[idx]
        if planar:
            ax.plot(p[0], p[1], marker, color="k", ms=8, mfc="none", mew=1.5, zorder=6)
        else:
            ax.plot([p[0]], [p[1]], [p[2]], marker, color="k", ms=8, mfc="none", mew=1.5)
    lines = _title_lines(result, problem, title, cmp)
    ax.set_title("\n".join(lines), fontsize=9.5, loc="left",
                 color="k" if result.success else "firebrick")
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    save_figure(fig, path)
    return fig


CONTACT_COLOR = "tab:orange"


def rest_shape(scene, N: int) -> Optional[np.ndarray]:
    """Nodes (N+1, 3) of the unloaded natural shape from the start clamp (None for a
    straight rod or a start that is not a clamp): drawn faintly beside the equilibrium."""
    from rodopt.discrete.geometry import curve_from_darboux
    from rodopt.scene import Clamp, Scene
    if not isinstance(scene, Scene) or scene.rod.straight or not isinstance(scene.start, Clamp):
        return None
    L = scene.rod.length
    h = np.full(N, L / N)
    k2, k3, tau = scene.rod.natural_at((np.arange(N) + 0.5) * L / N)
    return curve_from_darboux(np.asarray(scene.start.position), np.asarray(scene.start.tangent),
                              scene.start.director, np.column_stack([tau, k2, k3]), h)


def _draw_obstacles_planar(ax, scene, X) -> None:
    """Planes as lines, posts (axis ⟂ plane) and spheres as circles, tubes along the
    plane as their two walls, over the drawn region."""
    from matplotlib.patches import Circle

    from rodopt.scene import Cylinder, Plane, Scene
    if not isinstance(scene, Scene) or not scene.obstacles:
        return
    lo, hi = X[:, :2].min(axis=0), X[:, :2].max(axis=0)
    pad = 0.25 * max(float(np.max(hi - lo)), 1e-9)
    lo, hi = lo - pad, hi + pad
    for k, o in enumerate(scene.obstacles):
        label = "obstacle" if k == 0 else None
        if isinstance(o, Plane) or (isinstance(o, Cylinder) and abs(o.axis[2]) < 0.5):
            if isinstance(o, Plane):
                lines = [(np.asarray(o.point)[:2], np.asarray(o.normal)[:2])]
            else:
                n = np.array([-o.axis[1], o.axis[0]])
                lines = [(np.asarray(o.point)[:2] + s * o.radius * n, n) for s in (1.0, -1.0)]
            for q, n in lines:
                d = np.array([-n[1], n[0]])
                span = np.linspace(-1.0, 1.0, 2) * float(np.linalg.norm(hi - lo))
                P = q[None, :] + np.outer(span, d) + np.outer(np.ones(2), (d @ (0.5 * (lo + hi) - q)) * d)
                ax.plot(P[:, 0], P[:, 1], "-", color="0.35", lw=2.0, label=label)
                label = None
        else:
            c = np.asarray(o.point if isinstance(o, Cylinder) else o.center)[:2]
            ax.add_patch(Circle(tuple(c), o.radius, fill=not getattr(o, "inside", False), fc="0.85",
                                ec="0.35", lw=1.5, label=label))


def _draw_contact(ax, X, contact, a: float, planar: bool) -> None:
    """Contact points and the contact forces on them (arrows, longest = 2 a-lengths)."""
    f = np.asarray(contact.forces)
    on = np.flatnonzero(np.linalg.norm(f, axis=1) > 1e-9 * max(float(np.max(np.linalg.norm(f, axis=1))), 1e-300))
    if not on.size:
        return
    scale = 2.0 * a / float(np.max(np.linalg.norm(f[on], axis=1)))
    P, V = X[on], f[on] * scale
    if planar:
        ax.plot(P[:, 0], P[:, 1], "o", color=CONTACT_COLOR, ms=4, zorder=7, label="contact")
        ax.quiver(P[:, 0], P[:, 1], V[:, 0], V[:, 1], color=CONTACT_COLOR, angles="xy", scale_units="xy",
                  scale=1.0, width=0.004, zorder=7, label="contact force")
    else:
        ax.plot(P[:, 0], P[:, 1], P[:, 2], "o", color=CONTACT_COLOR, ms=4, label="contact")
        ax.quiver(P[:, 0], P[:, 1], P[:, 2], V[:, 0], V[:, 1], V[:, 2], color=CONTACT_COLOR, label="contact force")


def _draw_planar(ax, X, ref, M, Fe, a, N) -> None:
    from matplotlib.collections import LineCollection
    if ref is not None:
        # on top of the (thicker) rod: at small errors it would otherwise be hidden
        ax.plot(ref[:, 0], ref[:, 1], "--", color=REF_COLOR, lw=1.2, label="continuum reference",
                zorder=5)
    ax.plot(X[:, 0], X[:, 1], "-", color=ROD_COLOR, lw=3.0, alpha=0.75, zorder=3,
            marker="o" if N <= 80 else None, ms=3, label=f"rodopt (N = {N})")
    for k, (col, name) in enumerate(((D2_COLOR, "d2"), (D3_COLOR, "d3")), start=1):
        d = Fe[:, :, k]
        inplane = np.linalg.norm(d[:, :2], axis=1) > 0.3
        if inplane.any():
            seg = np.stack([M[inplane, :2], M[inplane, :2] + a * d[inplane, :2]], axis=1)
            ax.add_collection(LineCollection(seg, colors=col, lw=1.6, zorder=4, label=name))
        up, down = ~inplane & (d[:, 2] > 0), ~inplane & (d[:, 2] <= 0)
        label = f"{name} ⊥ plane (⊙ +z, ⊗ −z)"
        if up.any():
            ax.plot(M[up, 0], M[up, 1], ls="none", marker=r"$\odot$", ms=7, color=col, zorder=4,
                    label=label)
        if down.any():
            ax.plot(M[down, 0], M[down, 1], ls="none", marker=r"$\otimes$", ms=7, color=col,
                    zorder=4, label=None if up.any() else label)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.grid(True, lw=0.4, alpha=0.5)


def _draw_spatial(ax, X, ref, M, Fe, a, N, finite) -> None:
    ax.plot(X[:, 0], X[:, 1], X[:, 2], "-", color=ROD_COLOR, lw=3.0, alpha=0.75,
            marker="o" if N <= 80 else None, ms=3, label=f"rodopt (N = {N})")
    if ref is not None:         # after the rod, so that it stays visible on top of it
        ax.plot(ref[:, 0], ref[:, 1], ref[:, 2], "--", color=REF_COLOR, lw=1.2,
                label="continuum reference")
    for k, (col, name) in enumerate(((D2_COLOR, "d2"), (D3_COLOR, "d3")), start=1):
        for j, (m, d) in enumerate(zip(M, Fe[:, :, k])):
            q = m + a * d
            ax.plot([m[0], q[0]], [m[1], q[1]], [m[2], q[2]], "-", color=col, lw=1.6,
                    label=name if j == 0 else None)
    lo = finite.min(axis=0) - a if finite.size else -np.ones(3)
    hi = finite.max(axis=0) + a if finite.size else np.ones(3)
    rng = hi - lo
    # equal aspect, except that a flat direction is widened to 15 % of the largest
    rng_shown = np.maximum(rng, 0.15 * rng.max())
    mid = 0.5 * (lo + hi)
    ax.set_xlim(mid[0] - rng_shown[0] / 2, mid[0] + rng_shown[0] / 2)
    ax.set_ylim(mid[1] - rng_shown[1] / 2, mid[1] + rng_shown[1] / 2)
    ax.set_zlim(mid[2] - rng_shown[2] / 2, mid[2] + rng_shown[2] / 2)
    ax.set_box_aspect(tuple(rng_shown))
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    ax.set_zlabel("z")


# ---------------------------------------------------------------------------- convergence

def plot_convergence(table, path=None, title: Optional[str] = None):
    """Log-log errors against N for energy, shape, tip and reaction, with the fitted order
    in the legend and an N⁻² guide line.

    Series that are NaN or zero at every N are left out; N at which the solve did not
    converge are marked by a vertical line.

    Parameters
    ----------
    table : ConvergenceTable
        ``rodopt.convergence.convergence_table(...)``.
    path : str or path-like, optional
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from rodopt.problems.convergence import QUANTITIES, fitted_order
    Ns = np.asarray(table.Ns, float)
    if Ns.size == 0:
        raise ValueError("the convergence table has no N values")
    fig = new_figure((6.4, 4.8))
    ax = fig.add_subplot()
    firsts = []
    # hollow markers of decreasing size: series that coincide (e.g. shape and tip errors
    # of a cantilever) stay visible
    markers = dict(zip(QUANTITIES, [("o", 9), ("s", 7), ("D", 5), ("^", 5)]))
    for q in QUANTITIES:
        e = np.asarray(table.errors.get(q, []), float)
        if e.size != Ns.size:
            continue
        ok = np.isfinite(e) & (e > 0)
        if not ok.any():
            continue
        p = (table.orders or {}).get(q)
        p = fitted_order(Ns, e) if p is None else p
        if np.nanmax(e[ok]) < 1e-10:
            note = "round-off"
        elif np.isfinite(p):
            note = f"order {p:.2f}"
        else:
            note = "order n/a"
        marker, ms = markers[q]
        ax.loglog(Ns[ok], e[ok], "-", marker=marker, ms=ms, mfc="none", mew=1.4,
                  label=f"{q} ({note})")
        if np.nanmax(e[ok]) >= 1e-10:
            firsts.append(e[ok][0] * (Ns[ok][0] / Ns[0]) ** 2)
    if firsts:
        guide = math.exp(float(np.mean(np.log(firsts)))) * (Ns / Ns[0]) ** -2.0
        ax.loglog(Ns, guide, ":", color="0.35", lw=1.5, label="N⁻² guide")
    else:
        ax.text(0.5, 0.5, "no finite nonzero errors", transform=ax.transAxes, ha="center",
                va="center", color="firebrick")
        ax.set_xscale("log")
    failed = [N for N, s in zip(table.Ns, table.statuses) if s != "converged"]
    for i, N in enumerate(failed):
        ax.axvline(N, color="firebrick", lw=0.8, alpha=0.6,
                   label="not converged" if i == 0 else None)
    ax.set_xlabel("N (edges)")
    ax.set_ylabel("error against the continuum reference")
    ax.set_title(title or f"{table.problem}: convergence", fontsize=10)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    save_figure(fig, path)
    return fig


#: rodopt's own variants: solid lines, filled markers, one family of blues (5 colours ×
#: 9 markers, distinct for up to 45 series)
OURS_COLORS = ("#08306b", "#2171b5", "#4eb3d3", "#006d6a", "#6a51a3")
OURS_MARKERS = "osD^vph<>"
#: peers: dashed lines, hollow markers, greys and warm colours (4 × 7: up to 28 series)
PEER_COLORS = ("0.15", "#d95f02", "0.55", "#a50f15")
PEER_MARKERS = "osD^vPX"


def is_rodopt_label(label: str) -> bool:
    """Whether a series label names one of rodopt's own variants (``"rodopt ..."``)
    rather than a peer code; the default of ``plot_speed_vs_error(ours=...)``."""
    return label.startswith("rodopt")


def series_styles(labels: Sequence[str], ours: Callable[[str], bool] = is_rodopt_label) -> dict:
    """A line style for each label, distinct within ``labels`` and deterministic per label.

    rodopt's variants (``ours(label)`` true) get solid lines with filled markers in
    ``OURS_COLORS``, peers dashed lines with hollow markers in ``PEER_COLORS``.  Each
    label's preferred (colour, marker) slot is fixed by a CRC-32 of the label (stable
    across processes and row orders); when two labels of the same figure want the same
    slot, the later one in sorted order takes the next free slot.  Beyond 45 rodopt
    series or 28 peers the slots repeat.

    Parameters
    ----------
    labels : sequence of str
    ours : callable, optional
        ``ours(label) -> bool``: is this one of rodopt's variants?

    Returns
    -------
    dict
        ``label -> {"color", "marker", "linestyle", "markerfacecolor"}`` (keyword
        arguments of ``Axes.plot``).
    """
    out: dict[str, dict] = {}
    taken: dict[bool, set] = {True: set(), False: set()}
    for label in sorted(set(labels)):
        mine = bool(ours(label))
        colors, markers = (OURS_COLORS, OURS_MARKERS) if mine else (PEER_COLORS, PEER_MARKERS)
        n = len(colors) * len(markers)  # coprime lengths: slot k -> (k % colours, k % markers) is 1:1
        k = zlib.crc32(label.encode()) % n
        for step in range(n):
            if (k + step) % n not in taken[mine]:
                k = (k + step) % n
                break
        taken[mine].add(k)
        color = colors[k % len(colors)]
        out[label] = {"color": color, "marker": markers[k % len(markers)],
                      "linestyle": "-" if mine else "--",
                      "markerfacecolor": color if mine else "none"}
    return out


def plot_speed_vs_error(rows: Sequence[Mapping[str, Any]], path=None, title: Optional[str] = None,
                        xlabel: str = "total time [s]", ylabel: str = "error",
                        ours: Callable[[str], bool] = is_rodopt_label):
    """Log-log error against time, one series per ``label`` (a variant, a peer code ...).

    Every series has its own (colour, marker, line style), fixed by its label
    (``series_styles``): rodopt's variants solid with filled markers in blues, peers
    dashed with hollow markers in greys and warm colours.

    Parameters
    ----------
    rows : sequence of mappings
        Each with ``label`` (str), ``seconds`` (> 0) and ``error`` (> 0); an optional
        ``N`` is written next to its point.  Points with a non-finite or non-positive
        time or error cannot be drawn on log axes and are left out.  Within a series,
        points are joined in order of increasing time.
    path : str or path-like, optional
    title, xlabel, ylabel : str, optional
    ours : callable, optional
        ``ours(label) -> bool``: is the series one of rodopt's variants (default: the
        label starts with ``"rodopt"``)?  The others are drawn as peers.

    Returns
    -------
    matplotlib.figure.Figure
    """
    groups: dict[str, list] = {}
    for i, row in enumerate(rows):
        missing = [k for k in ("label", "seconds", "error") if k not in row]
        if missing:
            raise ValueError(f"rows[{i}]: missing key {missing[0]!r} "
                             "(each row needs label, seconds and error)")
        try:
            t, e = float(row["seconds"]), float(row["error"])
        except (TypeError, ValueError):
            raise ValueError(f"rows[{i}]: seconds and error must be numbers, got "
                             f"{row['seconds']!r} and {row['error']!r}") from None
        groups.setdefault(str(row["label"]), []).append((t, e, row.get("N")))
    if not groups:
        raise ValueError("rows is empty")
    styles = series_styles(list(groups), ours)
    fig = new_figure((6.4, 4.8))
    ax = fig.add_subplot()
    drawn = 0
    for label, pts in groups.items():
        pts = sorted(((t, e, n) for t, e, n in pts if math.isfinite(t) and math.isfinite(e)
                      and t > 0 and e > 0), key=lambda r: r[0])
        if not pts:
            continue
        t = np.array([r[0] for r in pts])
        e = np.array([r[1] for r in pts])
        line, = ax.loglog(t, e, ms=5, mew=1.2, label=label, **styles[label])
        drawn += 1
        for ti, ei, n in pts:
            if n is not None:
                ax.annotate(f"{n}", (ti, ei), textcoords="offset points", xytext=(4, 4),
                            fontsize=7, color=line.get_color())
    if drawn == 0:
        ax.text(0.5, 0.5, "no positive finite (time, error) points", transform=ax.transAxes,
                ha="center", va="center", color="firebrick")
        ax.set_xscale("log")
        ax.set_yscale("log")
    else:
        ax.legend(fontsize=8)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title or "error against time", fontsize=10)
    ax.grid(True, which="both", lw=0.4, alpha=0.5)
    save_figure(fig, path)
    return fig
