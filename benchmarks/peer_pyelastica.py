"""Peer benchmark: the alpha = 2 planar cantilever with PyElastica (dynamic relaxation).

PyElastica (https://github.com/GazzolaLab/PyElastica) only integrates the Cosserat-rod
dynamics, so a static equilibrium is obtained by damped explicit time stepping.  This
script sets up the same problem rodopt solves statically and measures the tip error
PyElastica reaches and what it costs.

Problem (identical to ``benchmarks/core_scaling.py``): length L = 1, bending stiffness
EI = 1, clamped at the origin with tangent +x, dead tip force (0, -2, 0), no gravity.
Exact static tip (elliptic integrals): (0.839358279175, -0.493457480397).

Rod model in PyElastica
-----------------------
* radius r = 0.01 (L/r = 100) and Young's modulus E = 4/(pi r^4), so E*pi*r^4/4 = EI = 1;
* shear modulus G = E/(2(1 + 0.5)) = E/3 (Poisson ratio 0.5), passed as ``shear_modulus``.
  Then EA = 4e4 and the shear stiffness (4/3)GA = 1.8e4, so extension/shear are ~1e-4
  effects (the axial strain actually reached is reported, ~3.5e-5);
* density rho = 1/(pi r^2), i.e. mass per unit length rho*A = 1.  With L = EI = rho*A = 1
  the bending time scale L^2 sqrt(rho A / EI) is 1 (first cantilever mode omega_1 = 3.52).
  The density only sets the time unit: the number of steps needed to settle is
  independent of it, because the explicit step is limited by the axial/shear waves,
  c = sqrt(E/rho) = 200 here, and both time scales scale with sqrt(rho).

Numerics
--------
* ``CosseratRod.straight_rod`` + ``OneEndFixedBC`` on node 0 and element 0 (clamp);
* ``EndpointForces`` on the last node, ramped up linearly over ``ramp_up_time`` = 0.5;
* ``AnalyticalLinearDamper`` with ``uniform_damping_constant`` = gamma (1/time, applied to
  both v and omega); gamma = 8 (~ 2.3 omega_1) was the fastest-settling of
  {2, 3, 5, 8, 12} in a scan at n = 20;
* ``PositionVerlet`` via ``integrate``; dt = 0.75 min(dx, 1.5 r) / c.  The dx/c part is
  the axial CFL limit; the 1.5 r/c part is the shear-rotation mode of one element
  (omega ~ (4/3) c / r), which limits coarse grids.  Observed stability limits: n = 20
  stable at 8e-5, unstable at 1e-4; n = 50 stable 6e-5, unstable 7e-5; n = 100 stable 4e-5,
  unstable 5e-5; n = 200 unstable at 2.5e-5.  (PyElastica's examples use dt = 0.01..0.07 dx
  with much softer materials, c ~ 10; with this stiff, nearly inextensible rod that
  rule is unstable.)
* A ``CallBacks`` callback samples the tip every 0.05 time units to find when the tip
  has settled (``time_to_plateau``: stays within 1e-5 of its final value; ~3.4 time units
  for every n with these settings, hence the default final_time = 4) and when the tip
  error first stays below 1e-2 / 3e-3 / 1e-3 (``time_to_tol``, with a wall-time estimate
  seconds * t / final_time).

``seconds`` times only ``integrate`` (time.perf_counter), after a warm-up call that
triggers numba's JIT compilation (numba also caches the compiled code on disk, so the
cold cost depends on whether the cache exists; the warm-up entry reports it).

Run: ``python benchmarks/peer_pyelastica.py [--out results/peer-pyelastica.json]``.
If pyelastica is not installed it prints ``{"skipped": "pyelastica not installed"}``.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import json
import math
import os
import platform
import sys
import time

import numpy as np

try:  # PyElastica is an optional peer, not a dependency of rodopt
    import elastica as ea

    HAVE_ELASTICA = True
except Exception:  # pragma: no cover - depends on the environment
    ea = None
    HAVE_ELASTICA = False

TIP = np.array([0.839358279175, -0.493457480397])
LENGTH = 1.0
EI = 1.0
TIP_FORCE = np.array([0.0, -2.0, 0.0])
RADIUS = 0.01
YOUNGS = 4.0 * EI / (math.pi * RADIUS**4)  # E * pi r^4 / 4 = EI
SHEAR = YOUNGS / (2.0 * (1.0 + 0.5))  # Poisson ratio 0.5
DENSITY = 1.0 / (math.pi * RADIUS**2)  # rho * A = 1
WAVE_SPEED = math.sqrt(YOUNGS / DENSITY)  # axial wave speed c = sqrt(E / rho)
RAMP_UP_TIME = 0.5
DAMPING = 8.0
SAMPLE_DT = 0.05  # callback sampling period (simulation time)
TOLERANCES = (1e-2, 3e-3, 1e-3)


def stable_dt(n_elem: int, safety: float = 0.75) -> float:
    """Explicit step below the axial-CFL and element shear-rotation limits."""
    dx = LENGTH / n_elem
    return safety * min(dx, 1.5 * RADIUS) / WAVE_SPEED


if HAVE_ELASTICA:

    class _Simulator(
        ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping, ea.CallBacks
    ):
        pass

    class _TipRecorder(ea.CallBackBaseClass):
        """Samples time, tip position and max |v| every ``step_skip`` steps."""

        def __init__(self, step_skip: int, history: list) -> None:
            super().__init__()
            self.step_skip = step_skip
            self.history = history

        def make_callback(self, system, time, current_step: int) -> None:
            if current_step % self.step_skip == 0:
                self.history.append(
                    (
                        float(time),
                        float(system.position_collection[0, -1]),
                        float(system.position_collection[1, -1]),
                        float(np.abs(system.velocity_collection).max()),
                    )
                )


def _first_time_below(times: np.ndarray, err: np.ndarray, tol: float):
    """Earliest sampled time after which the tip error stays below ``tol``."""
    above = np.nonzero(err >= tol)[0]
    if above.size == 0:
        return float(times[0])
    if above[-1] == len(err) - 1:
        return None
    return float(times[above[-1] + 1])


def cantilever_tip(
    n_elem: int, final_time: float, dt: float, damping: float = DAMPING
) -> dict:
    """Relax the alpha = 2 cantilever with PyElastica and measure the tip."""
    if not HAVE_ELASTICA:
        raise RuntimeError("pyelastica not installed")
    sim = _Simulator()
    rod = ea.CosseratRod.straight_rod(
        n_elem,
        np.zeros(3),  # start: clamp at the origin
        np.array([1.0, 0.0, 0.0]),  # tangent +x
        np.array([0.0, 0.0, 1.0]),  # normal (circular section: any perpendicular)
        LENGTH,
        RADIUS,
        DENSITY,
        youngs_modulus=YOUNGS,
        shear_modulus=SHEAR,
    )
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    sim.add_forcing_to(rod).using(
        ea.EndpointForces, np.zeros(3), TIP_FORCE.copy(), ramp_up_time=RAMP_UP_TIME
    )
    sim.dampen(rod).using(
        ea.AnalyticalLinearDamper, uniform_damping_constant=damping, time_step=dt
    )
    history: list = []
    step_skip = max(1, int(round(SAMPLE_DT / dt)))
    sim.collect_diagnostics(rod).using(_TipRecorder, step_skip=step_skip, history=history)
    sim.finalize()

    n_steps = max(1, int(round(final_time / dt)))
    stepper = ea.PositionVerlet()
    # integrate() prints "Final time of simulation is ..."; keep stdout clean for JSON.
    with contextlib.redirect_stdout(io.StringIO()):
        t0 = time.perf_counter()
        ea.integrate(stepper, sim, n_steps * dt, n_steps=n_steps, progress_bar=False)
        seconds = time.perf_counter() - t0

    tip = rod.position_collection[:2, -1].copy()
    tip_error = float(np.linalg.norm(tip - TIP))
    strain = np.abs(rod.lengths / rod.rest_lengths - 1.0)
    vmax = float(np.abs(rod.velocity_collection).max())
    stable = bool(np.all(np.isfinite(rod.position_collection)) and strain.max() < 1e-2)

    hist = np.array(history) if history else np.zeros((0, 4))
    if len(hist):
        hist = np.vstack([hist, [[n_steps * dt, tip[0], tip[1], vmax]]])
    times = hist[:, 0]
    errs = np.linalg.norm(hist[:, 1:3] - TIP, axis=1)
    # tip settled: distance to the final tip stays below 1e-5 from this time on
    dist_final = np.linalg.norm(hist[:, 1:3] - tip, axis=1)
    t_plateau = _first_time_below(times, dist_final, 1e-5) if len(hist) else None
    final = float(n_steps * dt)
    to_tol = {}
    for tol in TOLERANCES:
        t_tol = _first_time_below(times, errs, tol) if len(hist) else None
        to_tol[f"{tol:g}"] = {
            "sim_time": t_tol,
            "seconds_est": None if t_tol is None else seconds * t_tol / final,
        }
    return {
        "n_elem": int(n_elem),
        "dt": float(dt),
        "final_time": final,
        "seconds": float(seconds),
        "tip": [float(tip[0]), float(tip[1])],
        "tip_error": tip_error,
        "axial_strain_max": float(strain.max()),
        "converged_velocity": vmax,
        "stable": stable,
        "steps": int(n_steps),
        "us_per_step": 1e6 * seconds / n_steps,
        "damping": float(damping),
        "time_to_plateau": t_plateau,
        "seconds_to_plateau_est": None if t_plateau is None else seconds * t_plateau / final,
        "time_to_tol": to_tol,
    }


def _write_atomic(path: str, text: str) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="also write the JSON here (atomically)")
    ap.add_argument("--n-elem", type=int, nargs="+", default=[20, 50, 100, 200, 400, 600])
    ap.add_argument("--final-time", type=float, default=4.0)
    ap.add_argument("--damping", type=float, default=DAMPING)
    args = ap.parse_args()

    if not HAVE_ELASTICA:
        text = json.dumps({"skipped": "pyelastica not installed"})
        print(text)
        if args.out:
            _write_atomic(args.out, text + "\n")
        return

    # Warm-up: first call compiles (or loads from numba's disk cache) every kernel.
    t0 = time.perf_counter()
    warm = cantilever_tip(20, 0.01, stable_dt(20), args.damping)
    warm_total = time.perf_counter() - t0
    warm.update(
        {
            "warmup": True,
            "call_seconds": warm_total,
            "note": "JIT warm-up (not a result); seconds include numba compilation "
            "or cache loading",
        }
    )
    results = [warm]
    for n in args.n_elem:
        r = cantilever_tip(n, args.final_time, stable_dt(n), args.damping)
        r["warmup"] = False
        results.append(r)
        print(
            f"n={n} dt={r['dt']:.3g} T={r['final_time']:g} {r['seconds']:.2f}s "
            f"err={r['tip_error']:.3e}",
            file=sys.stderr,
            flush=True,
        )
    meta = {
        "machine": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "pyelastica": getattr(ea, "__version__", None) or _dist_version("pyelastica"),
        "radius": RADIUS,
        "youngs_modulus": YOUNGS,
        "shear_modulus": SHEAR,
        "density": DENSITY,
        "wave_speed": WAVE_SPEED,
        "ramp_up_time": RAMP_UP_TIME,
    }
    for r in results:
        r["setup"] = meta
    text = json.dumps(results, indent=1)
    print(text)
    if args.out:
        _write_atomic(args.out, text + "\n")


def _dist_version(name: str):
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:
        return None


if __name__ == "__main__":
    main()
