"""Dot products and norms that give the same bits in every process.

BLAS kernels (behind numpy's ``@`` and ``einsum``) may sum in an order that
depends on the memory alignment of their operands, so the same loop run in two
processes (a test and ``fmpy simulate``, or two Dask workers) can differ in the
last bit and then drift. ``np.sum`` sums pairwise in an order fixed by the
length alone: every reduction of the controller goes through here.
"""
import math

import numpy as np


def dot(a, b):
    """sum_k a_k b_k as a float."""
    return float(np.sum(np.multiply(a, b)))


def norm(a):
    """Euclidean norm ||a||."""
    return math.sqrt(dot(a, a))


def matvec(matrix, vector):
    """matrix @ vector, row by row."""
    return np.sum(np.multiply(matrix, vector), axis=-1)


def quadratic_form(vector, matrix):
    """vector^T matrix vector."""
    return dot(vector, matvec(matrix, vector))
