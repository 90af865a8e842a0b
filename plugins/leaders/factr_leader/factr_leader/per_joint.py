"""Turning config values that are one number or one value per joint into (dof,) arrays."""

from __future__ import annotations

import numpy as np


def per_joint(value, dof: int, name: str) -> np.ndarray:
    """`value` (a number or a list of `dof` numbers) as a float64 (dof,) array; ValueError naming `name`."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        return np.full(dof, float(arr))
    if arr.shape != (dof,):
        raise ValueError(f"{name} has {arr.size} values but the arm has {dof} joints")
    return arr.copy()
