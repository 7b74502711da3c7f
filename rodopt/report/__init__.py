"""What a person reads: figures (``plotting``, ``branch_plot``, ``figure``), exports
(``export``), and the reports and the study behind ``results/`` (``reports``, ``study``);
files are written through ``rodopt.atomic``.

May import: everything below it (problems, analysis, solve, references, ...); nothing
below imports it.
"""
