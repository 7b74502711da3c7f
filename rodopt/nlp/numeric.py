"""Numeric calls of CasADi Functions on numpy arrays, through CasADi's function buffers.

Calling a ``casadi.Function`` on numpy arrays converts every argument to a ``DM`` and
every result back, element by element through SWIG: ≈ 235 µs to convert a vector of
3000 numbers in and 165 µs out, on this project's 2-core Xeon — more than an IPOPT
iteration of a small batch.  ``Function.buffer()`` evaluates on memory the caller
owns (≈ 2 µs a call); ``call`` wraps it.  A buffer is made per call (≈ 6 µs), so that
two threads calling one Function never share its memory, and IPOPT's statistics are
read from that call's own buffer (without the counters and timers, which a buffer
accumulates, see ``_this_call``).
"""
from __future__ import annotations

from typing import Optional, Sequence

import casadi as ca
import numpy as np


def sizes(fn: ca.Function) -> tuple:
    """``(nnz_in, nnz_out)``: the number of stored entries of each input and output
    (kept on the Function object, so that it goes with it); ``ValueError`` for a sparse
    output, whose stored entries are not the dense matrix the callers read."""
    got = getattr(fn, "_rodopt_sizes", None)
    if got is None:
        sparse = [fn.name_out(i) for i in range(fn.n_out()) if not fn.sparsity_out(i).is_dense()]
        if sparse:  # its stored entries would not be the matrix rodopt reads
            raise ValueError(f"{fn.name()}: numeric.call reads dense outputs only, not {', '.join(sparse)}")
        got = (tuple(fn.nnz_in(i) for i in range(fn.n_in())), tuple(fn.nnz_out(i) for i in range(fn.n_out())))
        try:
            fn._rodopt_sizes = got
        except AttributeError:  # pragma: no cover - a proxy without attributes: computed each call
            pass
    return got


def call(fn: ca.Function, args: Sequence[Optional[np.ndarray]], outputs: Optional[Sequence[int]] = None,
         stats: bool = False):
    """Evaluate ``fn`` numerically.

    Parameters
    ----------
    fn : casadi.Function
        Any Function (an ``nlpsol``, a post-processing map).
    args : sequence of ndarray or None, one per input
        Each input's stored entries, in CasADi's column-major order (a dense (n, K)
        input whose column k is point k is the points' vectors concatenated, i.e. a
        C-ordered (K, n) array); None for an input left at zero (e.g. an nlpsol's
        unused starting multipliers).
    outputs : sequence of int, optional
        The outputs to compute (default all); the others are not written, and a
        Function may skip them.
    stats : bool
        Also return the call's statistics (``Function.stats()`` of this evaluation:
        IPOPT's return status, iterations and timers for an ``nlpsol``).

    Returns
    -------
    list of ndarray
        The requested outputs' stored entries, flat, in ``outputs``' order (a dense
        (rows, K) output is ``out.reshape(K, rows).T``); with ``stats``, ``(outputs,
        stats_dict)``.

    Raises
    ------
    RuntimeError
        What CasADi raises during the evaluation (e.g. IPOPT's ill-posed bounds); with
        ``stats`` the exception carries ``ipopt_stats = {}`` (the buffer's memory holds
        an earlier call's statistics, not this one's).
    """
    nin, nout = sizes(fn)
    if len(args) != len(nin):
        raise ValueError(f"{fn.name()}: expected {len(nin)} inputs, got {len(args)}")
    buf, evaluate = fn.buffer()
    keep = []
    for i, a in enumerate(args):
        if a is None:
            continue
        a = np.ascontiguousarray(a, dtype=float).reshape(-1)
        if a.size != nin[i]:
            raise ValueError(f"{fn.name()}: input {fn.name_in(i)} has {nin[i]} entries, got {a.size}")
        keep.append(a)
        buf.set_arg(i, memoryview(a))
    which = range(len(nout)) if outputs is None else outputs
    out = []
    for i in which:
        r = np.empty(nout[i])
        buf.set_res(i, memoryview(r))
        out.append(r)
    try:
        evaluate()
    except RuntimeError as exc:
        if stats:  # none: the memory's statistics would be an earlier call's
            exc.ipopt_stats = {}
        raise
    return (out, _this_call(buf)) if stats else out


#: statistics that a buffer's memory accumulates over its calls (``Function.call`` resets
#: them, a buffer's evaluation does not)
CUMULATIVE = ("n_call_", "t_proc_", "t_wall_")


def _this_call(buf) -> dict:
    """The statistics of the call just made, without the counters and timers that
    accumulate over the memory's calls (``CUMULATIVE``; a difference would need a second
    ``stats()``, ≈ 50 µs with IPOPT's iteration history)."""
    try:
        st = buf.stats()
    except RuntimeError:  # no statistics: the evaluation stopped before it began
        return {}
    return {k: v for k, v in st.items() if not k.startswith(CUMULATIVE)}
