"""Figures of a parameter sweep's table (``rodopt.sweep``): any column against a swept
parameter with the stability of every point (``plot_sweep``), and for two parameters a
map of the stable, unstable and failed regions (``plot_sweep_map``).  matplotlib is
imported when a figure is drawn (``rodopt.report.figure``)."""
from __future__ import annotations

from typing import Optional, Sequence

import numpy as np

from .figure import new_figure, save_figure

#: point classes, in legend order, with their map colours
CLASSES = ("stable", "unstable", "degenerate", "not computed", "failed")
COLOURS = {"stable": "#9fd89b", "unstable": "#f7b267", "degenerate": "#b39ddb",
           "not computed": "#d0d0d0", "failed": "#e04040"}
#: line style of each class in ``plot_sweep``
STYLES = {"stable": "-", "unstable": "--", "degenerate": ":", "not computed": "-."}


def swept_parameters(table) -> list:
    """The parameter columns of a sweep table (between ``chunk`` and ``status``) that
    take more than one value."""
    cols = list(table.columns)
    try:
        params = cols[cols.index("chunk") + 1: cols.index("status")]
    except ValueError:
        raise ValueError("not a sweep table (rodopt.sweep): no 'chunk' and 'status' columns") from None
    return [c for c in params if table[c].nunique() > 1]


def point_classes(table) -> np.ndarray:
    """The class of each row: failed (not converged), else its stability verdict
    (``unknown`` and ``not computed`` both as "not computed")."""
    ok = table["success"].to_numpy(bool)
    ver = table["stability"].astype(str).to_numpy()
    out = np.where(np.isin(ver, ("stable", "unstable", "degenerate")), ver, "not computed").astype(object)
    out[~ok] = "failed"
    return out


def _check_column(table, name: str, what: str) -> None:
    if name not in table.columns:
        raise ValueError(f"{what}: {name!r} is not a column of the table "
                         f"(columns: {', '.join(map(str, table.columns))})")


def _runs(xs: np.ndarray, ys: np.ndarray, cls: np.ndarray) -> list:
    """Polylines ``(class, x, y)`` of consecutive converged points of one class; where the
    class changes the two lines meet half-way; a failed point breaks the line."""
    runs, cur_x, cur_y, cur_c = [], [], [], None
    for i in range(len(xs)):
        c = cls[i]
        if c == "failed" or not np.isfinite(ys[i]):
            if cur_x:
                runs.append((cur_c, cur_x, cur_y))
            cur_x, cur_y, cur_c = [], [], None
            continue
        if cur_c is not None and c != cur_c:
            xm, ym = 0.5 * (xs[i - 1] + xs[i]), 0.5 * (ys[i - 1] + ys[i])
            runs.append((cur_c, cur_x + [xm], cur_y + [ym]))
            cur_x, cur_y = [xm], [ym]
        cur_x.append(xs[i])
        cur_y.append(ys[i])
        cur_c = c
    if cur_x:
        runs.append((cur_c, cur_x, cur_y))
    return runs


def plot_sweep(table, x: str, y: str = "energy", path=None, by: Optional[Sequence[str]] = None,
               title: Optional[str] = None):
    """Column ``y`` of a sweep table against the parameter ``x``: one line per value of
    the other swept parameters (``by``), stable parts solid, unstable dashed, degenerate
    dotted, stability not computed dash-dotted; the points that did not converge as red
    × on the axis.  Written atomically to ``path`` if given; returns the figure."""
    _check_column(table, x, "x")
    _check_column(table, y, "y")
    if by is None:
        by = [c for c in swept_parameters(table) if c != x]
    for b in by:
        _check_column(table, b, "by")
    cls_all = point_classes(table)
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    groups = table.groupby(list(by), sort=True) if by else [((), table)]
    colours = [f"C{k % 10}" for k in range(10)]
    failed_x = []
    for k, (key, sub) in enumerate(groups):
        sub = sub.sort_values(x, kind="stable")
        xs = sub[x].to_numpy(float)
        ys = sub[y].to_numpy(float)
        cls = cls_all[sub.index.to_numpy()] if len(sub) else np.array([])
        key = key if isinstance(key, tuple) else (key,)
        label = ", ".join(f"{b} = {v:g}" if isinstance(v, (int, float)) else f"{b} = {v}"
                          for b, v in zip(by, key)) or None
        colour = colours[k % 10]
        for j, (c, rx, ry) in enumerate(_runs(xs, ys, cls)):
            ax.plot(rx, ry, STYLES[c], color=colour, lw=1.6, label=label if j == 0 else None)
        degenerate = cls == "degenerate"
        if degenerate.any():
            ax.plot(xs[degenerate], ys[degenerate], "D", color="k", ms=4)
        failed_x.extend(xs[cls == "failed"])
    if failed_x:
        ax.plot(failed_x, np.zeros(len(failed_x)), "x", color=COLOURS["failed"], ms=6, mew=1.5,
                transform=ax.get_xaxis_transform(), clip_on=False)
    from matplotlib.lines import Line2D
    present = set(cls_all)
    keys = [Line2D([], [], color="0.3", ls=STYLES[c], label=c) for c in STYLES if c in present]
    if "failed" in present:
        n_failed = int((cls_all == "failed").sum())
        keys.append(Line2D([], [], color=COLOURS["failed"], ls="", marker="x", label=f"failed ({n_failed})"))
    first = ax.legend(handles=keys, loc="upper left", fontsize=8, title="stability", title_fontsize=8)
    if by:
        ax.add_artist(first)
        ax.legend(loc="lower right", fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.grid(True, alpha=0.3)
    ax.set_title(title or f"{y} against {x}")
    save_figure(fig, path)
    return fig


def plot_sweep_map(table, x: str, y: str, path=None, value: Optional[str] = None,
                   title: Optional[str] = None):
    """A map over the parameters ``x`` and ``y`` of a sweep table: each point's cell shaded
    by its class (stable, unstable, degenerate, not computed, failed), with contours of
    the column ``value`` if given.  A full grid is drawn as cells, any other set of points
    as dots.  Other swept parameters must be fixed (filter the table first)."""
    _check_column(table, x, "x")
    _check_column(table, y, "y")
    if value is not None:
        _check_column(table, value, "value")
    others = [c for c in swept_parameters(table) if c not in (x, y)]
    if others:
        raise ValueError(f"the table also sweeps {', '.join(others)}: select one value of each first")
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch
    cls = point_classes(table)
    code = np.array([CLASSES.index(c) for c in cls])
    xs, ys = table[x].to_numpy(float), table[y].to_numpy(float)
    ux, uy = np.unique(xs), np.unique(ys)
    fig = new_figure()
    ax = fig.add_subplot(1, 1, 1)
    cmap = ListedColormap([COLOURS[c] for c in CLASSES])
    norm = BoundaryNorm(np.arange(len(CLASSES) + 1) - 0.5, len(CLASSES))
    full = len(ux) * len(uy) == len(table) and len(ux) > 1 and len(uy) > 1 \
        and len(set(zip(xs.tolist(), ys.tolist()))) == len(table)
    if full:
        ix, iy = np.searchsorted(ux, xs), np.searchsorted(uy, ys)
        C = np.zeros((len(uy), len(ux)), int)
        C[iy, ix] = code
        ax.pcolormesh(_edges(ux), _edges(uy), C, cmap=cmap, norm=norm, shading="flat")
        if value is not None:
            V = np.full(C.shape, np.nan)
            V[iy, ix] = table[value].to_numpy(float)
            if np.isfinite(V).sum() > 3:
                cs = ax.contour(ux, uy, V, colors="k", linewidths=0.8, linestyles="solid")
                ax.clabel(cs, fontsize=7)
    else:
        ax.scatter(xs, ys, c=code, cmap=cmap, norm=norm, s=25, edgecolors="0.3", linewidths=0.4)
    present = [c for c in CLASSES if c in set(cls)]
    ax.legend(handles=[Patch(color=COLOURS[c], label=f"{c} ({list(cls).count(c)})") for c in present],
              loc="best", fontsize=8)
    ax.set_xlabel(x)
    ax.set_ylabel(y)
    ax.set_title(title or (f"stability over {x} and {y}" + (f", contours of {value}" if value else "")))
    save_figure(fig, path)
    return fig


def _edges(u: np.ndarray) -> np.ndarray:
    """Cell edges around sorted centres (half-way between, the ends mirrored)."""
    mid = 0.5 * (u[1:] + u[:-1])
    return np.concatenate([[u[0] - (mid[0] - u[0])], mid, [u[-1] + (u[-1] - mid[-1])]])
