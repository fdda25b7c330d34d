"""Floor 4, analysis: metrics of the study (plain functions of recorded data), the PB space
(PCA, Procrustes, read-off), figures and the claims table. Imports config, io, robot, data
and names."""

from .metrics import ZMP_BOUND_M, collect_metrics, push_metrics, tension_change, zmp_error
from .pb_space import AffineStateReadout, grid_disparity, pb_pca

__all__ = ["ZMP_BOUND_M", "collect_metrics", "push_metrics", "tension_change", "zmp_error", "AffineStateReadout",
           "grid_disparity", "pb_pca"]
