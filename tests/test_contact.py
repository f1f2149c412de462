"""The contact law, one compiled function at a time, against hand calculations
(`packings.dem.contact`; conventions: n points from j to i, forces act on i)."""

import numpy as np
import pytest

from packings.dem import contact as c
from packings.dem import effects as fx
from packings.dem import kernels


def test_minimal_image_wraps_into_half_the_box():
    assert c.minimal_image(0.7, 1.0, 0.5) == pytest.approx(-0.3)
    assert c.minimal_image(-0.6, 1.0, 0.5) == pytest.approx(0.4)
    assert c.minimal_image(0.2, 1.0, 0.5) == 0.2
    assert c.minimal_image(0.5, 1.0, 0.5) == -0.5  # [-L/2, L/2): the upper end wraps
    assert c.minimal_image(-0.5, 1.0, 0.5) == -0.5


def test_contact_normal_of_a_3_4_5_triangle_and_of_coincident_centres():
    assert c.contact_normal(3.0, 4.0, 0.0, 25.0) == pytest.approx((5.0, 0.6, 0.8, 0.0))
    assert c.contact_normal(0.0, 0.0, 0.0, 0.0) == (0.0, 1.0, 0.0, 0.0)


def test_relative_velocity_adds_the_affine_compression():
    # v_i = (1, 0, 0), v_j = (0, 1, 0), x_i - x_j = (2, 0, 0), strain rate 0.1
    got = c.relative_velocity(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.1, 2.0, 0.0, 0.0)
    assert got == pytest.approx((0.8, -1.0, 0.0))


def test_lever_arms_end_in_the_middle_of_the_overlap():
    assert c.lever_arms(0.5, 0.6, 0.1) == pytest.approx((0.45, 0.55))


def test_spin_velocity_is_the_surface_velocity_difference_at_the_contact_point():
    rng = np.random.default_rng(3)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    wi, wj = rng.normal(size=3), rng.normal(size=3)
    ai, aj = 0.45, 0.55
    # surface velocities by hand: w x r, with r from each centre to the contact point
    surface_i = np.cross(wi, -ai * n)
    surface_j = np.cross(wj, aj * n)
    got = np.array(c.spin_velocity(ai, aj, *wi, *wj, *n))
    # the kernel subtracts it from v_i - v_j: what is left is the surface difference
    np.testing.assert_allclose(-got, surface_i - surface_j, rtol=1e-14, atol=1e-15)
    # and one case fully by hand: i spins about z, n = x, a_i = 0.5
    assert c.spin_velocity(0.5, 0.4, 0, 0, 1.0, 0, 0, 0, 1.0, 0, 0) == (0.0, 0.5, 0.0)


def test_normal_speed_and_tangential_velocity_split_the_relative_velocity():
    assert c.normal_speed(1.0, 2.0, 3.0, 0.0, 0.0, 1.0) == 3.0
    assert c.tangential_velocity(1.0, 2.0, 3.0, 3.0, 0.0, 0.0, 1.0) == (1.0, 2.0, 0.0)


def test_normal_spring_and_dashpot():
    assert c.normal_hooke(0.01, 100.0) == pytest.approx(1.0)
    assert c.normal_viscous(2.0, 0.5) == 1.0  # attractive rates are kept (not clipped)
    assert c.normal_viscous(-2.0, 0.5) == -1.0


def test_the_spring_is_turned_into_the_tangent_plane_with_its_length_then_advanced():
    # s = (0.3, 0, 0.4), |s| = 0.5; n = z: turned to (0.5, 0, 0); then + v_t dt = (0, 0.02, 0)
    got = c.transport_spring(0.3, 0.0, 0.4, 0.0, 0.0, 1.0, 0.0, 0.2, 0.0, 0.1)
    assert got == pytest.approx((0.5, 0.02, 0.0))
    # a new contact (zero spring) and a spring along n both start from zero
    assert c.transport_spring(0, 0, 0, 0, 0, 1.0, 1.0, 2.0, 0, 0.5) == (0.5, 1.0, 0.0)
    assert c.transport_spring(0, 0, 1.0, 0, 0, 1.0, 1.0, 0, 0, 0.5) == (0.5, 0.0, 0.0)


def test_tangential_trial_forces():
    assert c.tangential_spring(1.0, 2.0, 3.0, 2.0) == (-2.0, -4.0, -6.0)
    assert c.tangential_viscous(1.0, 2.0, 3.0, 0.5) == (-0.5, -1.0, -1.5)


def test_coulomb_limit_slides_at_mu_fn_and_keeps_the_spring_consistent():
    # trial (3, 4, 0), |f_t| = 5 > mu f_n = 0.5 x 2: limited to (0.6, 0.8, 0); its viscous part
    # (1, 0, 0) is not in the spring: s = -(f - f_d)/k_t = (0.2, -0.4, 0) with k_t = 2
    got = c.coulomb_limit(3.0, 4.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.5, 2.0)
    assert got[3] is True or got[3] == 1
    assert got[:3] == pytest.approx((0.6, 0.8, 0.0))
    assert got[4:] == pytest.approx((0.2, -0.4, 0.0))
    stuck = c.coulomb_limit(3.0, 4.0, 0.0, 1.0, 0.0, 0.0, 20.0, 0.5, 2.0)
    assert not stuck[3] and stuck[:3] == (3.0, 4.0, 0.0)
    # a tensile (or zero) normal force carries no tangential force
    loose = c.coulomb_limit(3.0, 4.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.5, 2.0)
    assert loose[3] and loose[:3] == (0.0, 0.0, 0.0)


def test_contact_torques_are_lever_cross_force_on_both_particles():
    # n = x, f_t = y on i, a_i = 0.5, a_j = 0.4: by hand r x F with r_i = -0.5 x, r_j = 0.4 x
    got = c.contact_torques(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.5, 0.4)
    assert got == pytest.approx((0.0, 0.0, -0.5, 0.0, 0.0, -0.4))
    rng = np.random.default_rng(5)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    ft = rng.normal(size=3)
    ft -= (ft @ n) * n
    got = np.array(c.contact_torques(*n, *ft, 0.45, 0.55))
    np.testing.assert_allclose(got[:3], np.cross(-0.45 * n, ft), atol=1e-15)
    np.testing.assert_allclose(got[3:], np.cross(0.55 * n, -ft), atol=1e-15)


def test_body_drags():
    assert c.background_drag(1.0, 2.0, 3.0, 0.5) == (-0.5, -1.0, -1.5)
    assert c.rotational_drag(1.0, 0.0, 0.0, 0.5, 2.0) == (-0.5, 0.0, 0.0)  # -gamma (d/2)^2 w


def _kernel_text(mu):
    chosen = fx.choose_effects({"kn": 1.0, "gamma_n": 0.1, "kt": 0.2, "gamma_t": 0.01, "mu": mu},
                               {"gamma_b": 0.01, "gamma_br": 0.001})
    return kernels.generate_source(chosen)[0]


def test_the_kernel_calls_the_contact_law_and_holds_no_formula_of_its_own():
    frictional = _kernel_text(0.1)
    for name in ("minimal_image", "contact_normal", "relative_velocity", "spin_velocity",
                 "transport_spring", "tangential_spring", "coulomb_limit", "contact_torques"):
        assert f"{name}(" in frictional, name
    assert "math.sqrt" not in frictional.split("def pair_forces")[1].split("def finish_forces")[0]
    frictionless = _kernel_text(0.0).split("import numpy as np", 1)[1]  # after the header
    for name in ("transport_spring", "coulomb_limit", "contact_torques", "spin_velocity",
                 "lever_arms", "tangential_velocity", "rotational_drag", "histf[", "slide["):
        assert name not in frictionless, name  # mu = 0: no tangential or rotational term
