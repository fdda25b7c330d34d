"""Metrics of the study, each a plain function of recorded data."""

from __future__ import annotations

from .collection import Dataset


def collect_metrics(dataset: Dataset) -> dict:
    """E1: falls and kept transitions (steps usable for training) of one collection."""
    return {"falls": int(dataset.falls.sum()), "steps": int(dataset.transition_mask().sum())}
