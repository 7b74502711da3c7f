"""From a scene to IPOPT and back: the structure of a scene's NLP and its nondimensional
parameters (``structure``), the configuration type (``state``), the symbolic build
(``build``, from the variables' ``layout``, the ``kinematics`` and the ``constraints``),
its caches in memory (``cache``) and compiled on disk (``compiled``), the
stacked Richardson levels (``stack``, ``richardson``), initial guesses (``guess``), the
IPOPT call (``ipopt``, ``status``), the second-order check (``stability``) and the
assembly of the one ``Result`` (``assemble``).

May import: ``rodopt.result``, ``rodopt.scene``, ``rodopt.discrete``, ``rodopt.validate``.
"""
