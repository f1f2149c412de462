"""The contact law of a pair and the body terms of a particle: every physical formula the DEM
kernels evaluate, as small compiled functions that can be read and tested one by one.

The kernel generator (`packings.dem.kernels`) decides which of these a scene's kernel calls
(from the effects it declares, `packings.dem.effects`) and how its arrays are laid out in
memory; it adds no physics of its own. Numba inlines every function here into the generated
kernel (`inline="always"`), so a call costs what the written-out formula costs, and the
kernel's floating-point options (fused multiply-adds in the pair loop) apply to them too.

Sign conventions of a pair (i, j): d = x_i - x_j (minimal image), the unit normal n = d/|d|
points from j to i, delta = r_i + r_j - |d| > 0 is the overlap and delta_dot = -(v_rel . n)
its rate (positive while approaching), v_t the tangential relative velocity of the contact
point, and forces are those acting on particle i (j receives the opposite). Units: those of
the scene (lengths in particle diameters, times in the scene's time unit).
"""

from __future__ import annotations

import math

import numba as nb


# --- geometry ----------------------------------------------------------------------------------
@nb.njit(inline="always")
def minimal_image(d, box, half_box):
    """The component d of a separation in the periodic box of side `box`, wrapped to
    [-box/2, box/2). Positions are wrapped every step, so |d| < box: selects, no floor."""
    return d - box if d >= half_box else (d + box if d < -half_box else d)


@nb.njit(inline="always")
def contact_normal(dx, dy, dz, r2):
    """(|d|, n) of the separation d with |d|^2 = r2. Coincident centres: any direction is a
    normal, and x is taken by rule."""
    r = math.sqrt(r2)
    inv_r = 1.0 / (r if r > 0.0 else 1.0)
    nx = dx * inv_r if r > 0.0 else 1.0
    return r, nx, dy * inv_r, dz * inv_r


# --- relative velocity of the contact point ------------------------------------------------------
@nb.njit(inline="always")
def relative_velocity(vix, viy, viz, vjx, vjy, vjz, erate, dx, dy, dz):
    """v_i - v_j of the centres: the non-affine velocities plus the affine part
    -erate (x_i - x_j) of the compressing box (strain rate erate > 0 compresses)."""
    return vix - vjx - erate * dx, viy - vjy - erate * dy, viz - vjz - erate * dz


@nb.njit(inline="always")
def lever_arms(ri, rj, delta):
    """Distances from the centres of i and j to the contact point (the middle of the overlap)."""
    return ri - 0.5 * delta, rj - 0.5 * delta


@nb.njit(inline="always")
def spin_velocity(ai, aj, wix, wiy, wiz, wjx, wjy, wjz, nx, ny, nz):
    """What the spins add to v_i - v_j at the contact point, with the sign that is subtracted:
    (a_i w_i + a_j w_j) x n."""
    ox = ai * wix + aj * wjx
    oy = ai * wiy + aj * wjy
    oz = ai * wiz + aj * wjz
    return oy * nz - oz * ny, oz * nx - ox * nz, ox * ny - oy * nx


@nb.njit(inline="always")
def normal_speed(vrx, vry, vrz, nx, ny, nz):
    """v_rel . n (negative while approaching: delta_dot = -v_rel . n)."""
    return vrx * nx + vry * ny + vrz * nz


@nb.njit(inline="always")
def tangential_velocity(vrx, vry, vrz, vn, nx, ny, nz):
    """v_t = v_rel - (v_rel . n) n, the sliding velocity of the contact point."""
    return vrx - vn * nx, vry - vn * ny, vrz - vn * nz


# --- normal force ---------------------------------------------------------------------------------
@nb.njit(inline="always")
def normal_hooke(delta, kn):
    """Linear elastic spring: k_n delta."""
    return kn * delta


@nb.njit(inline="always")
def normal_viscous(delta_dot, gamma_n):
    """Linear dashpot gamma_n d(delta)/dt. Not clipped: the attractive part during unloading is
    kept, as in the analytic linear spring-dashpot whose r and t_c the paper quotes."""
    return gamma_n * delta_dot


# --- tangential spring and trial force ------------------------------------------------------------
@nb.njit(inline="always")
def transport_spring(sx, sy, sz, nx, ny, nz, vtx, vty, vtz, dt):
    """This step's tangential spring from the stored one s: s turned into the current tangent
    plane with its length kept (a zero spring, a new contact, stays zero), then advanced by
    v_t dt (like x_{n+1} = x_n + v_{n+1/2} dt, so the elastic tangential force is second order
    as the normal one). Written without branches: whether a spring needs turning is
    unpredictable from one pair to the next."""
    sn = sx * nx + sy * ny + sz * nz
    s2 = sx * sx + sy * sy + sz * sz
    px = sx - sn * nx
    py = sy - sn * ny
    pz = sz - sn * nz
    p2 = px * px + py * py + pz * pz
    sc = math.sqrt(s2 / (p2 if p2 > 0.0 else 1.0))
    sc = sc if p2 > 0.0 else 0.0
    return px * sc + vtx * dt, py * sc + vty * dt, pz * sc + vtz * dt


@nb.njit(inline="always")
def tangential_spring(sx, sy, sz, kt):
    """Elastic tangential spring on the stored displacement s: -k_t s."""
    return -kt * sx, -kt * sy, -kt * sz


@nb.njit(inline="always")
def tangential_viscous(vtx, vty, vtz, gamma_t):
    """Tangential dashpot on the tangential contact-point velocity: -gamma_t v_t."""
    return -gamma_t * vtx, -gamma_t * vty, -gamma_t * vtz


# --- Coulomb limit (closes the tangential force) --------------------------------------------------
@nb.njit(inline="always")
def coulomb_limit(ftx, fty, ftz, fdx, fdy, fdz, fn, mu, kt):
    """Coulomb criterion with mu_s = mu_d = mu (Luding, Granular Matter 2008).

    (ft) is the trial tangential force, (fd) its viscous part. Returns the limited force, a
    sliding flag, and the spring displacement consistent with the limited force
    (s = -(f - f_d)/k_t; the caller keeps its own spring unless sliding). Written without
    branches (both outcomes computed, one selected), as the flag is unpredictable.
    """
    limit = mu * fn if fn > 0.0 else 0.0
    mag2 = ftx * ftx + fty * fty + ftz * ftz
    sliding = mag2 > limit * limit
    mag = math.sqrt(mag2)
    scale = limit / (mag if mag > 0.0 else 1.0)
    gx = ftx * scale if sliding else ftx
    gy = fty * scale if sliding else fty
    gz = ftz * scale if sliding else ftz
    inv_kt = 1.0 / kt
    return gx, gy, gz, sliding, -(gx - fdx) * inv_kt, -(gy - fdy) * inv_kt, -(gz - fdz) * inv_kt


# --- torques of the tangential force --------------------------------------------------------------
@nb.njit(inline="always")
def contact_torques(nx, ny, nz, ftx, fty, ftz, ai, aj):
    """Torques of the tangential force f_t (on i; -f_t on j) applied at the contact point:
    (-a_i n) x f_t on i and (a_j n) x (-f_t) on j, i.e. -a_i c and -a_j c with c = n x f_t."""
    cx = ny * ftz - nz * fty
    cy = nz * ftx - nx * ftz
    cz = nx * fty - ny * ftx
    return -ai * cx, -ai * cy, -ai * cz, -aj * cx, -aj * cy, -aj * cz


# --- particle (body) terms ------------------------------------------------------------------------
@nb.njit(inline="always")
def background_drag(vx, vy, vz, gamma_b):
    """Drag -gamma_b v on the non-affine velocity (a background medium)."""
    return -gamma_b * vx, -gamma_b * vy, -gamma_b * vz


@nb.njit(inline="always")
def rotational_drag(wx, wy, wz, radius, gamma_br):
    """Rotational drag torque -gamma_br (d/2)^2 omega (paper eqn (1) read dimensionally, see
    README: gamma_br (d/2) omega as printed is a force)."""
    c = -gamma_br * radius * radius
    return c * wx, c * wy, c * wz


# The functions the kernel calls whatever the scene (geometry and kinematics of a pair), and
# those it calls for a tangential force; the effects' own functions are named by the effects.
PAIR_FUNCTIONS = ("minimal_image", "contact_normal", "relative_velocity", "normal_speed")
TANGENTIAL_FUNCTIONS = ("tangential_velocity", "contact_torques")
ROTATION_FUNCTIONS = ("lever_arms", "spin_velocity")
