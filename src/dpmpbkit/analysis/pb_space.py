"""The space of parametric bias: how the trained p_k lie compared with the body states.

* :func:`pb_pca` -- PCA of the trained PBs (scikit-learn), the view the paper draws;
* :func:`grid_disparity` -- Procrustes disparity between the PBs and the standardised
  body-state grid (scipy): 0 when the PBs are the grid up to shift, rotation, reflection
  and one overall scale, 1 at worst;
* :class:`AffineStateReadout` -- the body state read off a p by an affine least-squares
  map fitted on the trained PBs (used for the error of online adaptation, E4).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def standardised(x: np.ndarray) -> np.ndarray:
    """Columns shifted to mean 0 and scaled to standard deviation 1 (constant columns to 0)."""
    x = np.asarray(x, dtype=float)
    std = x.std(0)
    return (x - x.mean(0)) / np.where(std > 0, std, 1.0)


def grid_disparity(pb: np.ndarray, grid: np.ndarray) -> float:
    """Procrustes disparity between trained PBs (K, N_p) and body states (K, 2), grid standardised."""
    from scipy.spatial import procrustes

    pb = np.asarray(pb, dtype=float)
    if pb.shape[0] != grid.shape[0]:
        raise ValueError(f"{pb.shape[0]} PBs but {grid.shape[0]} body states")
    if np.allclose(pb, pb[0]):
        return 1.0  # all PBs equal (e.g. a model trained without PB): no layout at all
    _, _, disparity = procrustes(standardised(grid), pb)
    return float(disparity)


@dataclass
class PBProjection:
    """A 2-D PCA view of the PB space, fitted on the trained PBs."""

    mean: np.ndarray
    components: np.ndarray  # (2, N_p)
    explained_variance_ratio: np.ndarray

    def __call__(self, p: np.ndarray) -> np.ndarray:
        return (np.asarray(p, dtype=float) - self.mean) @ self.components.T


def pb_pca(pb: np.ndarray, seed: int = 0) -> PBProjection:
    """PCA of the trained PBs (K, N_p) to 2 components."""
    from sklearn.decomposition import PCA

    pca = PCA(n_components=min(2, pb.shape[1]), random_state=seed).fit(np.asarray(pb, dtype=float))
    comps = pca.components_
    if comps.shape[0] < 2:  # N_p = 1: draw it on a line
        comps = np.vstack([comps, np.zeros_like(comps)])
    return PBProjection(pca.mean_, comps, pca.explained_variance_ratio_)


class AffineStateReadout:
    """Body state (spine, offset) read off p by the affine least-squares map fitted on the trained PBs."""

    def __init__(self, pb: np.ndarray, states: np.ndarray):
        pb = np.asarray(pb, dtype=float)
        states = np.asarray(states, dtype=float)
        design = np.hstack([pb, np.ones((len(pb), 1))])
        self.coef, *_ = np.linalg.lstsq(design, states, rcond=None)
        residual = design @ self.coef - states
        self.fit_error = float(np.sqrt(np.mean(np.sum(residual**2, axis=1))))
        self.fit_error_per_coordinate = np.sqrt(np.mean(residual**2, axis=0))

    def __call__(self, p: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(np.asarray(p, dtype=float))
        return np.hstack([p, np.ones((len(p), 1))]) @ self.coef
