"""Gaussian radial-basis networks with fixed centres and adapted output weights, eq. (3.1).

Basis (the seed's): g_j(z) = exp(-pi sigma^2 ||z - xi_j||^2) on the normalised
network input z = (x - centre) / scale, with the centres xi_j on a tensor grid
of ``nodes[k]`` equally spaced points over [-1, 1] in dimension k (one node: 0).

Why this choice (see also docs/derivation.md):
* normalising by the workspace's centre and half-width makes one width sigma
  meaningful in every dimension, whatever its unit;
* a tensor grid with a node count per dimension lets the designer spend
  centres only where the unknown function varies (a dimension with one node
  is covered by a single, wide Gaussian) and keeps the grid small in 7
  dimensions;
* the estimate is affine in the weights, f^a = theta^T g(z), which is what the
  adaptive laws and the Lyapunov proof need; an estimate may add a fixed
  offset (the initial mu estimate) that the weights then correct.
"""
import itertools

import numpy as np

from .reductions import squared_row_norms


class GaussianBasis:
    """The fixed part of a one-hidden-layer Gaussian network: centres, width, normalisation.

    Parameters
    ----------
    nodes : sequence of int
        Grid points per input dimension (>= 1 each).
    width : float
        sigma in exp(-pi sigma^2 ||z - xi||^2), on the normalised input [-].
    centre, scale : sequences of float
        The normalisation z = (x - centre) / scale, in the units of the input x.
    """

    def __init__(self, nodes, width, centre, scale):
        self.nodes = tuple(int(n) for n in nodes)
        self.width = float(width)
        self.centre = np.asarray(centre, dtype=float)
        self.scale = np.asarray(scale, dtype=float)
        axes = [np.linspace(-1.0, 1.0, n) if n > 1 else np.zeros(1) for n in self.nodes]
        self.centres = np.array(list(itertools.product(*axes)))  # (N, dimension)
        self._gain = np.pi * self.width**2

    @property
    def size(self):
        """Number of basis functions N."""
        return len(self.centres)

    def normalise(self, x):
        return (np.asarray(x, dtype=float) - self.centre) / self.scale

    def __call__(self, x):
        """g(x), shape (N,), each in (0, 1]."""
        d = self.centres - self.normalise(x)
        return np.exp(-self._gain * squared_row_norms(d))
