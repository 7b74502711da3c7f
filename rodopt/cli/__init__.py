"""Command line: ``rodopt list | solve | convergence | plot | export | study | sweep``.

Exit codes: 0 success, 1 a solve did not converge, 2 bad input (a one-line message on
stderr naming the file or option, never a traceback). ``plot`` and ``export`` still write
their file when the solve did not converge (the plot's title and the export's metadata
say so) and then exit with 1. ``list`` reports broken files of ``$RODOPT_PROBLEMS`` on
stderr and still exits with 0 (see ``LIST_HELP``).

The allowed values of the options come from where they are defined: length modes, clamp
forms and models from ``rodopt.nlp.structure``, bending variants from
``rodopt.discrete.energy``, export formats from ``rodopt.report.export``.

Modules: ``parser`` (the arguments and ``main``), ``commands`` (list, solve, plot, export,
convergence, study), ``sweep``, ``common`` (what they share).
"""
from __future__ import annotations

from .parser import build_parser, main

__all__ = ["build_parser", "main"]
