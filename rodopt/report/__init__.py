"""What a person reads: figures (``plotting``, ``branch_plot``, ``figure``), exports
(``export``), the reports and the study behind ``results/`` (``reports``, ``study``), and
atomic file writes (``atomic``).

May import: everything below it (problems, analysis, solve, references, ...); nothing
below imports it.
"""
