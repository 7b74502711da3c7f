"""What is done with many solves: following a branch in a parameter (``continuation``),
through folds (``arclength``), and locating critical parameters.

May import: ``rodopt.solve`` and everything below it.
"""
