"""The balance controller's loss L and its compiled kernels (paper section II-E).

With z, f, l the model's normalised predictions over the horizon, u_seq in units of the
model's standard deviation of u, and Delta over the predicted sequence in the paper's
(1-based) indices::

    L = ||z_[1:N] - z_ref|| + C_f ||f_[3:N] - f_[2:N-1]|| + C_l ||l_[3:N] - l_[2:N-1]|| + C_u ||u_seq||

:func:`losses` evaluates L for a batch of candidates and :func:`loss_gradient` gives
dL/dpred and the direct dL/du of one, compiled with numba; the learning rates of the
candidates are :func:`learning_rates`.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def learning_rates(n_batch: int, gamma_max: float) -> np.ndarray:
    """The N^control_batch learning rates dividing [0, gamma_max] exponentially.

    gamma_i = gamma_max * (2^i - 1) / (2^(N-1) - 1), i = 0 .. N-1: 0 (keep the current
    u_seq), then doubling gaps up to gamma_max. For N = 10, gamma_max = 0.1:
    0, 0.000196, 0.000587, 0.00137, 0.00293, 0.00606, 0.0123, 0.0249, 0.0499, 0.1.
    """
    if n_batch < 2:
        return np.array([gamma_max], dtype=float)
    i = np.arange(n_batch)
    return gamma_max * (2.0**i - 1) / (2.0 ** (n_batch - 1) - 1)


@njit(cache=True, error_model="numpy")
def _distance(pred, row, start, stop, ref):
    """||pred[row, :, start:stop] - ref|| over all N predicted steps."""
    total = 0.0
    for k in range(pred.shape[1]):
        for j in range(start, stop):
            d = np.float64(pred[row, k, j]) - ref[j - start]
            total += d * d
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def _change(pred, row, start, stop):
    """||x_[3:N] - x_[2:N-1]|| (paper's 1-based steps) of x = pred[row, :, start:stop]."""
    total = 0.0
    for k in range(2, pred.shape[1]):
        for j in range(start, stop):
            d = np.float64(pred[row, k, j]) - np.float64(pred[row, k - 1, j])
            total += d * d
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def _u_norm(u, row, u_offset):
    total = 0.0
    for k in range(u.shape[1]):
        total += (u[row, k] + u_offset) ** 2
    return np.sqrt(total)


@njit(cache=True, error_model="numpy")
def losses(pred, u, z_ref, parts, weights, u_offset, out):
    """The loss L (the module docstring) of every row of pred (B, N, N_s)
    and u (B, N) into out (B,); parts = [[start, stop]] of z, f and l; weights = (C_f, C_l, C_u)."""
    for b in range(pred.shape[0]):
        total = _distance(pred, b, parts[0, 0], parts[0, 1], z_ref)
        for i in range(2):
            if weights[i] != 0.0:
                total += weights[i] * _change(pred, b, parts[i + 1, 0], parts[i + 1, 1])
        if weights[2] != 0.0:
            total += weights[2] * _u_norm(u, b, u_offset)
        out[b] = total


@njit(cache=True, error_model="numpy")
def loss_gradient(pred, row, u, z_ref, parts, weights, u_offset):
    """dL/dpred (N, N_s) and the direct dL/du (N,) of row ``row``; a norm of 0 gives 0."""
    n, n_s = pred.shape[1], pred.shape[2]
    g = np.zeros((n, n_s))
    start, stop = parts[0, 0], parts[0, 1]
    norm = _distance(pred, row, start, stop, z_ref)
    if norm > 0:
        for k in range(n):
            for j in range(start, stop):
                g[k, j] = (np.float64(pred[row, k, j]) - z_ref[j - start]) / norm
    for i in range(2):
        start, stop = parts[i + 1, 0], parts[i + 1, 1]
        norm = _change(pred, row, start, stop) if weights[i] != 0.0 else 0.0
        if norm > 0:
            for k in range(2, n):
                for j in range(start, stop):
                    d = weights[i] * (np.float64(pred[row, k, j]) - np.float64(pred[row, k - 1, j])) / norm
                    g[k, j] += d
                    g[k - 1, j] -= d
    g_u = np.zeros(n)
    norm = _u_norm(u, row, u_offset) if weights[2] != 0.0 else 0.0
    if norm > 0:
        for k in range(n):
            g_u[k] = weights[2] * (u[row, k] + u_offset) / norm
    return g, g_u
