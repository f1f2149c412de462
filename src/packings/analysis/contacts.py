"""Gained and lost contacts between two frames (paper Fig. 5)."""

from __future__ import annotations

import numpy as np


def _keys(i: np.ndarray, j: np.ndarray, n: int) -> np.ndarray:
    a = np.minimum(i, j).astype(np.int64)
    b = np.maximum(i, j).astype(np.int64)
    return a * n + b


def contact_changes(i_a, j_a, i_b, j_b, n_particles: int) -> tuple[int, int]:
    """(gained, lost): contacts present in frame b but not a, and in a but not b."""
    ka = _keys(np.asarray(i_a), np.asarray(j_a), n_particles)
    kb = _keys(np.asarray(i_b), np.asarray(j_b), n_particles)
    gained = np.setdiff1d(kb, ka, assume_unique=False).size
    lost = np.setdiff1d(ka, kb, assume_unique=False).size
    return int(gained), int(lost)


def particles_changing(i_a, j_a, i_b, j_b, n_particles: int) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks (N,) of particles that gain / lose at least one contact from a to b."""
    ka = _keys(np.asarray(i_a), np.asarray(j_a), n_particles)
    kb = _keys(np.asarray(i_b), np.asarray(j_b), n_particles)
    new = np.setdiff1d(kb, ka)
    gone = np.setdiff1d(ka, kb)
    gain = np.zeros(n_particles, dtype=bool)
    lose = np.zeros(n_particles, dtype=bool)
    gain[new // n_particles] = True
    gain[new % n_particles] = True
    lose[gone // n_particles] = True
    lose[gone % n_particles] = True
    return gain, lose
