"""Figures of equilibrium branches (``plot_branch``): a quantity along a continuation,
with the stability verdict of every point and the folds.  Shares the figure helpers of
``rodopt.report.figure`` (headless Agg figures, atomic writes)."""
from __future__ import annotations

from typing import Optional

import numpy as np

from .figure import new_figure, save_figure

BRANCH_QUANTITIES = ("energy", "tip", "reaction")


def _branch_series(branch, quantity: str, support: Optional[str]) -> list:
    if quantity == "energy":
        return [("energy", np.asarray(branch.energy, float))]

    def varying(V, names):
        V = np.asarray(V, float).reshape(len(branch.parameter), -1)
        scale = max(1.0, float(np.nanmax(np.abs(V))) if V.size else 1.0)
        keep = [j for j in range(V.shape[1]) if np.nanmax(V[:, j]) - np.nanmin(V[:, j]) > 1e-9 * scale]
        if not keep:
            return [(names[0].rsplit(" ", 1)[0] + " |·|", np.linalg.norm(V, axis=1))]
        return [(names[j], V[:, j]) for j in keep]

    if quantity == "tip":
        return varying(branch.tip, ["tip x", "tip y", "tip z"])
    names = list(branch.reactions[0]) if branch.reactions else []
    if not names:
        raise ValueError("the branch has no reactions (no Clamp or Pin)")
    support = support or names[0]
    if support not in names:
        raise ValueError(f"support must be one of {names}, got {support!r}")
    force = np.array([r[support].force for r in branch.reactions])
    return varying(force, [f"{support} force {c}" for c in "xyz"])


def _point_class(verdict: str) -> str:
    if verdict in ("stable", "unstable", "degenerate"):
        return verdict
    return "unknown"


def plot_branch(branch, path=None, quantity: str = "energy", support: Optional[str] = None,
                parameter_label: str = "parameter", title: Optional[str] = None):
    """A quantity along an equilibrium branch: stable parts solid, unstable parts dashed
    with × at the unstable points, degenerate points (bifurcations, critical points) as
    black diamonds, points of unknown stability dotted; the folds of an arclength branch
    (``branch.folds``) as vertical dash-dotted lines.  Points are joined in branch order,
    so a branch that turns back at a fold is drawn as it was followed.

    Parameters
    ----------
    branch : Branch
        ``rodopt.continuation(...)``.
    path : str or path-like, optional
    quantity : {"energy", "tip", "reaction"}
        ``"tip"``: the components of the last node that vary along the branch;
        ``"reaction"``: the varying force components of ``support``.
    support : str, optional
        ``"start"`` or ``"end"`` (default: the first support with a reaction).
    parameter_label : str
        x-axis label.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.lines import Line2D
    if quantity not in BRANCH_QUANTITIES:
        raise ValueError(f"quantity must be one of {', '.join(BRANCH_QUANTITIES)}, got {quantity!r}")
    p = np.asarray(branch.parameter, float)
    if p.size == 0:
        raise ValueError("the branch has no points")
    series = _branch_series(branch, quantity, support)
    cls = [_point_class(v) for v in branch.verdict]
    fig = new_figure((6.4, 4.8))
    ax = fig.add_subplot()
    styles = {"solid": "-", "dashed": "--", "dotted": ":"}
    used = set()
    for k, (name, y) in enumerate(series):
        color = f"C{k}"
        ax.plot([], [], "-", color=color, lw=2, label=name)
        seg_style = []
        for i in range(len(p) - 1):
            a, b = cls[i], cls[i + 1]
            if "unstable" in (a, b):
                seg_style.append("dashed")
            elif a in ("stable", "degenerate") and b in ("stable", "degenerate"):
                seg_style.append("solid")
            else:
                seg_style.append("dotted")
        i = 0
        while i < len(seg_style):      # one polyline per run of equal style (clean dashes)
            j = i
            while j + 1 < len(seg_style) and seg_style[j + 1] == seg_style[i]:
                j += 1
            ax.plot(p[i:j + 2], y[i:j + 2], styles[seg_style[i]], color=color, lw=2)
            used.add(seg_style[i])
            i = j + 1
        c = np.array(cls)
        st = c == "stable"
        if st.any() and len(p) <= 40:      # show the sampling, unless it is dense
            ax.plot(p[st], y[st], "o", color=color, ms=3.5)
        un = c == "unstable"
        if un.any():
            ax.plot(p[un], y[un], "x", color=color, ms=7, mew=1.8)
            used.add("dashed")
        dg = c == "degenerate"
        if dg.any():
            ax.plot(p[dg], y[dg], "D", color="k", ms=6)
            used.add("degenerate")
    for i, f in enumerate(getattr(branch, "folds", None) or []):
        ax.axvline(f, color="0.4", ls="-.", lw=0.9, label="fold" if i == 0 else None)
    proxies = []
    if "solid" in used:
        proxies.append(Line2D([], [], color="k", ls="-", label="stable"))
    if "dashed" in used:
        proxies.append(Line2D([], [], color="k", ls="--", marker="x", label="unstable"))
    if "degenerate" in used:
        proxies.append(Line2D([], [], color="k", ls="none", marker="D", label="degenerate"))
    if "dotted" in used or (len(p) == 1 and cls[0] == "unknown"):
        proxies.append(Line2D([], [], color="k", ls=":", label="stability unknown"))
    handles, labels = ax.get_legend_handles_labels()
    ax.legend(handles + proxies, labels + [h.get_label() for h in proxies], fontsize=8)
    ax.set_xlabel(parameter_label)
    ax.set_ylabel({"energy": "energy", "tip": "tip position", "reaction": "reaction force"}[quantity])
    head = title or f"branch: {quantity} ({len(p)} points)"
    if not branch.complete:
        msg = branch.message if len(branch.message) <= 90 else branch.message[:87] + "..."
        head += f"\nincomplete: {msg}"
    ax.set_title(head, fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    save_figure(fig, path)
    return fig


# ------------------------------------------------------------------------- speed vs error
