"""Analysis helpers: jamming point, events, contact changes, Table 1 assembly."""

import numpy as np
import pandas as pd
import pytest

from packings.analysis import contact_changes, particles_changing
from packings.analysis.jamming import jamming_fraction, threshold_crossing
from packings.analysis.tables import reference_table1, table1


def _branch(phi_j=0.64, alpha=1.2, noise=3e-5, seed=0):
    rng = np.random.default_rng(seed)
    phi = np.linspace(0.55, 0.71, 1600)
    p = 0.4 * np.clip(phi - phi_j, 0, None) ** alpha
    # rate-dependent collisional pressure below jamming, which a threshold would pick up
    p += noise * np.exp(-((phi - phi_j) / 0.02) ** 2) * (phi < phi_j)
    p += rng.normal(scale=1e-7, size=phi.size)
    return phi, np.abs(p)


def test_power_law_fit_recovers_phi_j_and_is_insensitive_to_its_lower_end():
    phi, p = _branch()
    est = [jamming_fraction(phi, p, lo, p_stop=0.022) for lo in (3e-4, 1e-3, 3e-3)]
    assert np.allclose(est, 0.64, atol=1.5e-3), est
    assert max(est) - min(est) < 2e-3


def test_threshold_crossing_is_the_last_upward_crossing():
    phi = np.array([0.5, 0.6, 0.61, 0.62, 0.63, 0.64])
    p = np.array([0.0, 2e-4, 0.0, 5e-5, 1.5e-4, 1e-3])
    assert threshold_crossing(phi, p, 1e-4) == pytest.approx(0.625)
    assert np.isnan(threshold_crossing(phi, np.zeros_like(phi), 1e-4))


def test_gained_and_lost_contacts():
    gained, lost = contact_changes([0, 1, 2], [1, 2, 3], [1, 2, 0], [0, 4, 3], 5)
    assert (gained, lost) == (2, 2)  # (0,1) kept in either order; (1,2),(2,3) lost
    gain, lose = particles_changing([0, 1, 2], [1, 2, 3], [1, 2, 0], [0, 4, 3], 5)
    assert gain.tolist() == [True, False, True, True, True]
    assert lose.tolist() == [False, True, True, True, False]


def test_coordination_of_touching_leaves_out_contact_free_particles():
    from packings.analysis.tables import coordination_of_touching

    # a triangle (0, 1, 2) and a pair (3, 4); particles 5..9 touch nothing
    i, j = [0, 1, 2, 3], [1, 2, 0, 4]
    assert coordination_of_touching(i, j, 10) == pytest.approx(2 * 4 / 5)
    assert coordination_of_touching(i, j, 5) == coordination_of_touching(i, j, 10)
    assert np.isnan(coordination_of_touching([], [], 10))


def test_table1_rows_match_the_reference_and_scale_the_energy_ratio():
    phi, p = _branch()
    stage = (p < 0.022).astype(int)
    stage = np.where(np.cumsum(p >= 0.022) > 0, 1, 0)
    s = pd.DataFrame({"phi": phi, "p": p, "p_contact": p, "stage": stage, "c": 7.0,
                      "ek": 1e-3, "ep": 1.0})
    ref = reference_table1()
    assert len(ref) == 8 and set(ref.columns) >= {"mu", "phi_j", "phi_pz", "ek_ep_pz", "c_pz"}
    t = table1({0.0: s, 0.1: s}, loading_rate=1e-5)
    assert t["ref_phi_j"].tolist() == [0.652, 0.614]
    assert t["ek_ep_pz_rate_scaled"].iloc[0] == pytest.approx(1e-3 * 1e-4)
    assert t["phi_pz"].iloc[0] == pytest.approx(phi[stage == 0][-1])
