"""rodopt — equilibria of inextensible elastic Kirchhoff rods.

The discrete energy of Dondl, Hounkpe & Jesenko (Γ-convergence of a discrete Kirchhoff
rod energy) is built symbolically in CasADi and minimised by IPOPT under hard
constraints (clamped frames, length).  The layers, from the bottom up, are described
in ``docs/architecture.md``; this file is the public face.
"""
from .analysis.arclength import arclength_continuation
from .analysis.continuation import Branch, CriticalPoint, continuation, critical_parameter, critical_point
from .analysis.executors import LocalPool
from .analysis.sweep import sweep
from .batch import solve_many
from .discrete.energy import DiscreteEnergy, discrete_energy
from .nlp.status import STATUSES
from .problems.compare import Comparison, compare
from .problems.files import problem_names
from .problems.registry import Problem, problem
from .result import Reaction, Result, Stability, Stats, Verdict
from .scene import Clamp, Cylinder, Free, Pin, Plane, PointLoad, PointSupport, Ring, Rod, Scene, Sphere, UniformLoad
from .solve import solve

__all__ = [
    "Rod", "Scene", "Ring", "Clamp", "Pin", "Free", "UniformLoad", "PointLoad", "PointSupport",
    "Plane", "Cylinder", "Sphere",
    "solve", "solve_many", "Result", "Reaction", "Stats", "Stability", "Verdict", "STATUSES",
    "discrete_energy", "DiscreteEnergy",
    "problem", "problem_names", "Problem", "compare", "Comparison",
    "continuation", "arclength_continuation", "critical_parameter", "critical_point", "Branch", "CriticalPoint",
    "sweep", "LocalPool",
]
__version__ = "0.1.0"
