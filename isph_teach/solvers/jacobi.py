"""The Jacobi (diagonal) preconditioner: the inverse of a matrix's diagonal."""
import numpy as np


def inverse_diagonal(d, weight=1.0):
    """weight / d, with 1 where d is zero (a row that Jacobi then leaves unscaled)."""
    return np.where(d != 0.0, weight / np.where(d != 0.0, d, 1.0), 1.0)
