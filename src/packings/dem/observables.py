"""Observables of a state, computed over the neighbour list in canonical pair order: contact
statistics and energies for the series, per-contact tables for frames, and the inverse (springs
of stored contacts put back into list slots)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from packings.dem.geometry import separation

SERIES_COLUMNS = (
    "step", "t", "strain", "strain_rate", "stage", "L", "phi", "p", "p_contact", "p_kinetic",
    "ek", "er", "ep_n", "ep_t", "ep", "ea", "n_contacts", "c", "c_star", "rattler_fraction",
    "p_slide", "max_overlap",
)


# An overlap of a quarter of the contact distance is far beyond the small-deformation regime of
# the linear contact model (the paper works at ~2 % deformation): treat it as a blow-up.
MAX_RELATIVE_OVERLAP = 0.25


@nb.njit(cache=True, inline="always")
def _pair_gap(x, rad, i, j, box, inv_box):
    """Minimal-image separation of i and j, their contact distance and squared distance."""
    dx, dy, dz = separation(x, i, j, box, inv_box)
    return dx, dy, dz, rad[i] + rad[j], dx * dx + dy * dy + dz * dz


@nb.njit(cache=True)
def contact_stats(x, rad, box, nstart, nj, canon, hist, slide, kn, kt, has_hist, counts):
    """Contacts, energies and sliding count over the list (in canonical pair order, `canon`);
    the energies are the quadratic ones 1/2 kn delta^2 and 1/2 kt |s|^2 with the coefficients
    the chosen effects declare (`effects.elastic_energy_coefficients`);
    per-particle contact counts."""
    n = x.shape[0]
    inv_box = 1.0 / box
    m = 0
    ep_n = 0.0
    ep_t = 0.0
    n_slide = 0
    max_rel_overlap = 0.0
    for i in range(n):
        counts[i] = 0
    for i in range(n):
        for kk in range(nstart[i], nstart[i + 1]):
            k = canon[kk]
            j = nj[k]
            dx, dy, dz, rs, r2 = _pair_gap(x, rad, i, j, box, inv_box)
            if r2 >= rs * rs:
                continue
            delta = rs - math.sqrt(r2)
            m += 1
            counts[i] += 1
            counts[j] += 1
            ep_n += 0.5 * kn * delta * delta
            rel = delta / rs
            if rel > max_rel_overlap:
                max_rel_overlap = rel
            if has_hist:
                ep_t += 0.5 * kt * (hist[k, 0] ** 2 + hist[k, 1] ** 2 + hist[k, 2] ** 2)
                if slide[k]:
                    n_slide += 1
    return m, ep_n, ep_t, n_slide, max_rel_overlap


@nb.njit(cache=True)
def contact_table(x, rad, box, nstart, nj, canon, fpair, hist, slide, has_hist):
    """Per-contact arrays for a frame, pairs in canonical order (i, then j): pairs, normal
    force, tangential force, branch, spring."""
    n = x.shape[0]
    inv_box = 1.0 / box
    m = 0
    for i in range(n):
        for kk in range(nstart[i], nstart[i + 1]):
            k = canon[kk]
            j = nj[k]
            _, _, _, rs, r2 = _pair_gap(x, rad, i, j, box, inv_box)
            if r2 < rs * rs:
                m += 1
    pairs = np.empty((m, 2), dtype=np.int64)
    fn = np.empty(m)
    ft = np.zeros((m, 3))
    branch = np.empty((m, 3))
    spring = np.zeros((m, 3))
    sliding = np.zeros(m, dtype=np.bool_)
    q = 0
    for i in range(n):
        for kk in range(nstart[i], nstart[i + 1]):
            k = canon[kk]
            j = nj[k]
            dx, dy, dz, rs, r2 = _pair_gap(x, rad, i, j, box, inv_box)
            if r2 >= rs * rs:
                continue
            r = math.sqrt(r2)
            if r > 0.0:
                nx = dx / r
                ny = dy / r
                nz = dz / r
            else:
                nx = 1.0
                ny = 0.0
                nz = 0.0
            f0 = fpair[k, 0]
            f1 = fpair[k, 1]
            f2 = fpair[k, 2]
            fnk = f0 * nx + f1 * ny + f2 * nz
            pairs[q, 0] = i
            pairs[q, 1] = j
            fn[q] = fnk
            if has_hist:
                ft[q, 0] = f0 - fnk * nx
                ft[q, 1] = f1 - fnk * ny
                ft[q, 2] = f2 - fnk * nz
                spring[q, 0] = hist[k, 0]
                spring[q, 1] = hist[k, 1]
                spring[q, 2] = hist[k, 2]
                sliding[q] = slide[k]
            branch[q, 0] = dx
            branch[q, 1] = dy
            branch[q, 2] = dz
            q += 1
    return pairs, fn, ft, branch, spring, sliding


@nb.njit(cache=True)
def load_pair_forces(nstart, nj, pairs, values, fpair):
    """Put stored pair forces of contacts (i < j) into the matching list slots."""
    for q in range(pairs.shape[0]):
        i = pairs[q, 0]
        j = pairs[q, 1]
        if i > j:
            i, j = j, i
        for k in range(nstart[i], nstart[i + 1]):
            if nj[k] == j:
                fpair[k, 0] = values[q, 0]
                fpair[k, 1] = values[q, 1]
                fpair[k, 2] = values[q, 2]
                break


@nb.njit(cache=True)
def load_springs(nstart, nj, pairs, springs, sliding, hist, slide):
    """Put stored springs of contacts (i < j) into the matching list slots."""
    missing = 0
    for q in range(pairs.shape[0]):
        i = pairs[q, 0]
        j = pairs[q, 1]
        if i > j:
            i, j = j, i
        found = False
        for k in range(nstart[i], nstart[i + 1]):
            if nj[k] == j:
                hist[k, 0] = springs[q, 0]
                hist[k, 1] = springs[q, 1]
                hist[k, 2] = springs[q, 2]
                slide[k] = sliding[q]
                found = True
                break
        if not found:
            missing += 1
    return missing
