"""Dot products and norms that give the same bits in every process, and fast on tiny vectors.

BLAS kernels (behind numpy's ``@`` and ``einsum``) may sum in an order that
depends on the CPU's kernel and on the operands' alignment, so the same loop
run in two processes (a test and ``fmpy simulate``, or two Dask workers) could
differ in the last bit and then drift. ``math.fsum`` is correctly rounded, so
its result does not depend on any order at all; on the controller's vectors
(2 to a few dozen entries) it is also several times faster than a numpy
reduction. Every reduction of the controller goes through here.
"""
import math
from operator import mul

import numpy as np


def _values(x):
    return x.tolist() if isinstance(x, np.ndarray) else x


def dot(a, b):
    """sum_k a_k b_k, correctly rounded."""
    return math.fsum(map(mul, _values(a), _values(b)))


def norm(a):
    """Euclidean norm ||a||."""
    return math.sqrt(dot(a, a))


def matvec(matrix, vector):
    """matrix @ vector, each row correctly rounded."""
    values = _values(vector)
    return np.array([math.fsum(map(mul, row, values)) for row in _values(matrix)])


def quadratic_form(vector, matrix):
    """vector^T matrix vector."""
    return dot(vector, matvec(matrix, vector))


def squared_row_norms(matrix):
    """||row||^2 of every row, correctly rounded."""
    return np.array([math.fsum(map(mul, row, row)) for row in _values(matrix)])
