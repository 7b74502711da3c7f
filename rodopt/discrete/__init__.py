"""The paper's mathematics, in numpy and CasADi alike: the discrete geometry of a framed
polygon (edges, tangents, Bishop frames, twist), the local energy terms, and the framed
spline whose exact integrals they are.

May import: numpy, casadi, ``rodopt.validate``.  Knows nothing of scenes or of the NLP.
"""
