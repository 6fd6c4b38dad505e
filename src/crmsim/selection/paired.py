"""What KN, the subset screening and the sequential screening compute alike on ``Y[repetition, draw,
alternative]``: the margin per repetition and the sample variances of the paired differences (the CRN form
that keeps each procedure valid under correlated columns)."""
from __future__ import annotations

import numpy as np

from .inputs import Margin


def _margins(delta, means: np.ndarray) -> np.ndarray:
    """delta per repetition (R,): absolute as given, or a Margin resolved at each repetition's best mean."""
    if isinstance(delta, Margin):
        return np.array([delta.value(v) for v in means.min(axis=1)])
    return np.full(means.shape[0], float(delta))


def _difference_variances(Y: np.ndarray, means: np.ndarray) -> np.ndarray:
    """S^2_il (R, k, k): sample variances of the paired differences y_i - y_l over the draws of Y (R, n, k)."""
    dev = Y - means[:, None, :]
    cov = np.einsum("rni,rnj->rij", dev, dev) / (Y.shape[1] - 1)
    var = np.einsum("rii->ri", cov)
    return np.maximum(var[:, :, None] + var[:, None, :] - 2.0 * cov, 0.0)

