"""Contact and body effects: one declaration per physical term, chosen by name per slot.

Each effect names the compiled functions of the contact law it calls (`packings.dem.contact`,
where every formula is), where its calls go in the generated kernel (its *hook*), which scene
parameters it reads and which state it needs ("history": a tangential spring per contact;
"rotation": angular velocities and torques). The kernel generator (`packings.dem.kernels`)
emits calls only for the effects of a scene, so an absent effect costs no instruction and no
memory. A slot left empty is the explicit model "none".

Adding an effect (rolling resistance, gravity, ...) is a new function in `contact` plus one
entry in `REGISTRY`; the kernel template is not edited. Sign conventions: `packings.dem.contact`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

# the formulas, re-exported where the effects were first defined
from packings.dem.contact import (  # noqa: F401
    background_drag,
    coulomb_limit,
    normal_hooke,
    normal_viscous,
    rotational_drag,
    tangential_spring,
    tangential_viscous,
    transport_spring,
)


@dataclass(frozen=True)
class Effect:
    """Declaration of one effect: where it plugs into the kernel and what it needs."""

    name: str
    slot: str
    hook: str
    code: tuple[str, ...]
    params: tuple[str, ...] = ()
    needs: frozenset[str] = field(default_factory=frozenset)
    functions: tuple[str, ...] = ()
    doc: str = ""
    # the update of the per-contact spring this effect keeps (hook pair_spring, before the
    # trial forces): from the stored (sx, sy, sz) to this step's (nsx, nsy, nsz)
    spring_code: tuple[str, ...] = ()
    # the elastic energy this effect stores, as (form, parameter): ("quadratic", "kn") is
    # 1/2 k_n delta^2 for a normal effect, 1/2 k_t |s|^2 for a tangential one; None for
    # dissipative effects. The series' E_p is summed from these declarations only.
    energy: tuple[str, str] | None = None


# Hooks of the generated kernel (see kernels.py):
#   pair_normal      adds to the scalar `fn`                  (inputs: delta, delta_dot)
#   pair_spring      turns the stored spring into the tangent plane and advances it to this
#                    step: (sx, sy, sz) -> (nsx, nsy, nsz)     (inputs: hist, n, vtx, dt)
#   pair_tangential  adds to the trial force (ftx, fty, ftz)  (inputs: nsx, nsy, nsz, vtx, ...)
#                    and to its viscous part (fdx, fdy, fdz)
#   pair_limit       limits the trial force, sets `sliding`, and the new spring (nsx, nsy, nsz)
#   particle_force   adds to (fx, fy, fz) of particle i       (inputs: vx, vy, vz)
#   particle_torque  adds to (tx, ty, tz) of particle i       (inputs: wx, wy, wz, radius)
REGISTRY: dict[str, dict[str, Effect]] = {
    "normal": {
        "hooke": Effect(
            "hooke", "normal", "pair_normal", ("fn += normal_hooke(delta, P_kn)",),
            ("kn",), functions=("normal_hooke",), doc="linear spring k_n delta",
            energy=("quadratic", "kn"),
        ),
    },
    "normal_damping": {
        "none": Effect("none", "normal_damping", "pair_normal", ()),
        "viscous": Effect(
            "viscous", "normal_damping", "pair_normal",
            ("fn += normal_viscous(delta_dot, P_gamma_n)",), ("gamma_n",),
            functions=("normal_viscous",), doc="dashpot gamma_n d(delta)/dt",
        ),
    },
    "tangential": {
        "none": Effect("none", "tangential", "pair_tangential", ()),
        "coulomb_spring": Effect(
            "coulomb_spring", "tangential", "pair_tangential",
            (
                "_ax, _ay, _az = tangential_spring(nsx, nsy, nsz, P_kt)",
                "ftx += _ax", "fty += _ay", "ftz += _az",
            ),
            ("kt",), frozenset({"history", "rotation", "tangential"}),
            functions=("tangential_spring", "transport_spring"),
            doc="tangential spring k_t on the elastic tangential displacement, Coulomb-limited",
            spring_code=(
                "nsx, nsy, nsz = transport_spring(hist[k, 0], hist[k, 1], hist[k, 2], "
                "nx, ny, nz, vtx, vty, vtz, dt)",
            ),
            energy=("quadratic", "kt"),
        ),
    },
    "tangential_damping": {
        "none": Effect("none", "tangential_damping", "pair_tangential", ()),
        "viscous": Effect(
            "viscous", "tangential_damping", "pair_tangential",
            (
                "_bx, _by, _bz = tangential_viscous(vtx, vty, vtz, P_gamma_t)",
                "ftx += _bx", "fty += _by", "ftz += _bz",
                "fdx += _bx", "fdy += _by", "fdz += _bz",
            ),
            ("gamma_t",), frozenset({"tangential"}), functions=("tangential_viscous",),
            doc="tangential dashpot gamma_t v_t",
        ),
    },
    "friction": {
        "none": Effect("none", "friction", "pair_limit", ()),
        "coulomb": Effect(
            "coulomb", "friction", "pair_limit",
            (
                "ftx, fty, ftz, sliding, _lx, _ly, _lz = coulomb_limit("
                "ftx, fty, ftz, fdx, fdy, fdz, fn, P_mu, P_kt)",
                "nsx = _lx if sliding else nsx",
                "nsy = _ly if sliding else nsy",
                "nsz = _lz if sliding else nsz",
            ),
            ("mu", "kt"), frozenset({"tangential"}), functions=("coulomb_limit",),
            doc="Coulomb limit |f_t| <= mu f_n, mu_s = mu_d = mu",
        ),
    },
    "background_drag": {
        "none": Effect("none", "background_drag", "particle_force", ()),
        "linear": Effect(
            "linear", "background_drag", "particle_force",
            (
                "_cx, _cy, _cz = background_drag(vx, vy, vz, P_gamma_b)",
                "fx += _cx", "fy += _cy", "fz += _cz",
            ),
            ("gamma_b",), functions=("background_drag",), doc="drag -gamma_b v (non-affine v)",
        ),
    },
    "rotational_drag": {
        "none": Effect("none", "rotational_drag", "particle_torque", ()),
        "linear": Effect(
            "linear", "rotational_drag", "particle_torque",
            (
                "_ex, _ey, _ez = rotational_drag(wx, wy, wz, radius, P_gamma_br)",
                "tx += _ex", "ty += _ey", "tz += _ez",
            ),
            ("gamma_br",), frozenset({"rotation"}), functions=("rotational_drag",),
            doc="rotational drag -gamma_br (d/2)^2 omega",
        ),
    },
}

SLOTS = tuple(REGISTRY)


def choose_effects(contact: dict, background: dict, explicit: dict | None = None) -> dict[str, str]:
    """Derive the active effect per slot from the scene's parameters.

    mu = 0 (or k_t = 0) means no tangential force, hence no spring history and no rotation;
    a zero coefficient removes its term. `explicit` (slot -> model name) overrides, e.g. to run
    the general kernel with a zero coefficient in tests.
    """
    mu = float(contact.get("mu", 0.0))
    kt = float(contact.get("kt", 0.0))
    tangential = mu > 0.0 and kt > 0.0
    chosen = {
        "normal": "hooke",
        "normal_damping": "viscous" if contact.get("gamma_n", 0.0) > 0.0 else "none",
        "tangential": "coulomb_spring" if tangential else "none",
        "tangential_damping": (
            "viscous" if tangential and contact.get("gamma_t", 0.0) > 0.0 else "none"
        ),
        "friction": "coulomb" if tangential else "none",
        "background_drag": "linear" if background.get("gamma_b", 0.0) > 0.0 else "none",
        "rotational_drag": (
            "linear" if tangential and background.get("gamma_br", 0.0) > 0.0 else "none"
        ),
    }
    if explicit:
        for slot, model in explicit.items():
            if slot not in REGISTRY:
                raise ValueError(
                    f"effects: unknown slot '{slot}' (allowed: {', '.join(SLOTS)})"
                )
            if model not in REGISTRY[slot]:
                raise ValueError(
                    f"effects: unknown model '{model}' for slot '{slot}' "
                    f"(allowed: {', '.join(REGISTRY[slot])})"
                )
            chosen[slot] = model
    return chosen


def resolve(chosen: dict[str, str]) -> list[Effect]:
    """The Effect objects of a choice, with consistency checks between slots."""
    effects = [REGISTRY[slot][model] for slot, model in chosen.items()]
    has_spring = chosen.get("tangential", "none") != "none"
    for eff in effects:
        if "tangential" in eff.needs and not has_spring and eff.slot != "tangential":
            raise ValueError(
                f"effects: '{eff.slot}: {eff.name}' needs a tangential spring "
                "('tangential: coulomb_spring')"
            )
    if has_spring and chosen.get("friction", "none") == "none":
        raise ValueError("effects: 'tangential: coulomb_spring' needs 'friction: coulomb'")
    return effects


def needs(effects: list[Effect]) -> frozenset[str]:
    out: set[str] = set()
    for eff in effects:
        out |= eff.needs
    if "history" in out:
        out.add("rotation")
    return frozenset(out)


ENERGY_FORMS = ("quadratic",)


def elastic_energy_coefficients(chosen: dict[str, str], params: dict[str, float]
                                ) -> tuple[float, float]:
    """(k_normal, k_tangential) of the quadratic energies 1/2 k x^2 that the chosen normal and
    tangential effects declare (0 for 'none'). An effect with a force but no energy the
    observables know is refused, rather than reported with a wrong E_p."""
    out = []
    for slot in ("normal", "tangential"):
        eff = REGISTRY[slot][chosen.get(slot, "none")]
        if eff.name == "none":
            out.append(0.0)
            continue
        if eff.energy is None or eff.energy[0] not in ENERGY_FORMS:
            raise ValueError(f"effects: '{slot}: {eff.name}' declares no elastic energy of a "
                             f"known form ({', '.join(ENERGY_FORMS)}): E_p cannot be reported")
        out.append(float(params.get(eff.energy[1], 0.0)))
    return out[0], out[1]
