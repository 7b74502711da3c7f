"""The named boundary-value problems: the registry of problem files (``registry``; where
they are and how one is read, ``files``; their tables as scene objects, ``tables``; their
``[reference]``, ``reference_table``; the files themselves ship in the top-level
``problems/`` folder, installed as ``rodopt._problems``), the comparison of a result with its continuum reference
(``compare``) and convergence tables over N (``convergence``).

May import: ``rodopt.analysis`` (sweeps of a problem), ``rodopt.solve`` and below, and
``rodopt.references``.
"""
