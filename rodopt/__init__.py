"""rodopt — equilibria of inextensible elastic Kirchhoff rods.

The discrete energy of Dondl, Hounkpe & Jesenko (Γ-convergence of a discrete Kirchhoff
rod energy) is built symbolically in CasADi and minimised by IPOPT under hard
constraints (clamped frames, length).
"""
from .arclength import arclength_continuation
from .compare import Comparison, compare
from .continuation import Branch, CriticalPoint, continuation, critical_parameter, critical_point
from .energy import DiscreteEnergy, discrete_energy
from .problems import Problem, problem, problem_names
from .result import Reaction, Result, Stats
from .scene import Clamp, Free, Pin, Ring, Rod, Scene, UniformLoad
from .solve import solve
from .status import STATUSES

__all__ = [
    "Rod", "Scene", "Ring", "Clamp", "Pin", "Free", "UniformLoad",
    "solve", "Result", "Reaction", "Stats", "STATUSES",
    "discrete_energy", "DiscreteEnergy",
    "problem", "problem_names", "Problem", "compare", "Comparison",
    "continuation", "arclength_continuation", "critical_parameter", "critical_point", "Branch", "CriticalPoint",
]
__version__ = "0.1.0"
