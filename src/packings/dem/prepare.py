"""Initial states: random non-overlapping placement (by sequential addition at low density, or
by overlap removal directly at the target density), particle files, restarts."""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pandas as pd

from packings.config import ConfigError
from packings.dem.state import Interrupted, State

CSV_COLUMNS = ("x", "y", "z", "d", "vx", "vy", "vz", "wx", "wy", "wz")


@nb.njit(cache=True, nogil=True)
def _rsa_extend(d, box, order, q, tries, x, cells, fill, pool, u, max_tries, q_end):
    """Random sequential addition of spheres without overlap: place particles order[q:q_end],
    drawing trial positions (three numbers each) from `pool`, from pool[u] on. Resumable:
    returns (q, tries, u, status) with status 0 (order[:q_end] placed), 1 (`pool` used up
    while placing order[q] after `tries` tries: call again with the next numbers), 2 (a cell
    is full) or 3 (order[q] found no place in `max_tries` tries)."""
    ncell = cells.shape[0]
    size = box / ncell
    cap = cells.shape[3]
    while q < q_end:
        i = order[q]
        while tries < max_tries:
            if u + 3 > pool.shape[0]:
                return q, tries, u, 1
            p0 = pool[u] * box
            p1 = pool[u + 1] * box
            p2 = pool[u + 2] * box
            u += 3
            tries += 1
            c0 = min(int(p0 / size), ncell - 1)
            c1 = min(int(p1 / size), ncell - 1)
            c2 = min(int(p2 / size), ncell - 1)
            ok = True
            for o0 in range(-1, 2):
                if not ok:
                    break
                for o1 in range(-1, 2):
                    if not ok:
                        break
                    for o2 in range(-1, 2):
                        a = (c0 + o0) % ncell
                        b = (c1 + o1) % ncell
                        c = (c2 + o2) % ncell
                        for s in range(fill[a, b, c]):
                            j = cells[a, b, c, s]
                            dx = p0 - x[j, 0]
                            dy = p1 - x[j, 1]
                            dz = p2 - x[j, 2]
                            dx -= box * math.floor(dx / box + 0.5)
                            dy -= box * math.floor(dy / box + 0.5)
                            dz -= box * math.floor(dz / box + 0.5)
                            rs = 0.5 * (d[i] + d[j])
                            if dx * dx + dy * dy + dz * dz < rs * rs:
                                ok = False
                                break
                        if not ok:
                            break
            if ok:
                if fill[c0, c1, c2] >= cap:
                    return q, tries, u, 2
                x[i, 0] = p0
                x[i, 1] = p1
                x[i, 2] = p2
                cells[c0, c1, c2, fill[c0, c1, c2]] = i
                fill[c0, c1, c2] += 1
                break
        if tries >= max_tries:
            return q, tries, u, 3
        q += 1
        tries = 0
    return q, tries, u, 0


# particles per compiled placement call (~0.4 s at phi = 0.3 on the reference machine), so that
# a stop request is answered between calls; and random numbers drawn per refill of the pool
RSA_BATCH = 32768
RSA_POOL = 3 * (1 << 20)


def _rsa(d, box, rng, max_tries, total, should_stop=None):
    """(x, status) of the placement of all particles (largest first); status as the codes of
    `random_placement`'s error. At most `total` numbers are drawn from `rng`, in the order
    they are used, so the placement does not depend on RSA_BATCH or RSA_POOL."""
    n = d.shape[0]
    ncell = max(1, int(box / d.max()))
    cells = -np.ones((ncell, ncell, ncell, 64), dtype=np.int64)
    fill = np.zeros((ncell, ncell, ncell), dtype=np.int64)
    x = np.empty((n, 3))
    order = np.argsort(-d)
    q, tries, drawn, u = 0, 0, 0, 0
    pool = np.zeros(0)
    while q < n:
        if should_stop is not None and should_stop():
            raise Interrupted("stopped during the random placement (nothing to save); rerun "
                              "to start again")
        q, tries, u, status = _rsa_extend(d, box, order, q, tries, x, cells, fill, pool, u,
                                          max_tries, min(n, q + RSA_BATCH))
        if status == 1:
            if drawn + 3 > total:
                return x, -1
            size = min(RSA_POOL, total - drawn)
            pool = rng.random(size)
            drawn += size
            u = 0
        elif status == 2:
            return x, -2
        elif status == 3:
            return x, -(3 + int(order[q]))
    return x, 0


def _spread_bits(v: np.ndarray) -> np.ndarray:
    """Bits of v (< 2**21) moved to every third position: the 3D Morton interleave."""
    v = v.astype(np.uint64) & np.uint64(0x1FFFFF)
    for shift, mask in ((32, 0x1F00000000FFFF), (16, 0x1F0000FF0000FF), (8, 0x100F00F00F00F00F),
                        (4, 0x10C30C30C30C30C3), (2, 0x1249249249249249)):
        v = (v | (v << np.uint64(shift))) & np.uint64(mask)
    return v


# How a fresh packing is numbered. Both orders put neighbours at nearby indices; they differ in
# where the rest of a particle's partners lie. Along the Morton curve some partners sit across
# the boundary of a large Z-block, up to N/2 indices away (4.4 % of the list entries beyond
# 32 768 at N = 262 144), and their records come from memory twice a step. In cell-lexicographic
# order (x-slab, then y-pencil, then z cell) a particle's partners of higher index lie in its own
# pencil, the next pencils of its slab, or the next slab: a few fronts that advance with the
# sweep, each read in order (0.9 % beyond 32 768). One thread, mu = 0.1, jammed
# tiled boxes, ns per particle-step, Morton against lexicographic (alternating, best of 5):
# N = 4096 146.8 / 147.7, 32 768 154.5 / 155.8, 262 144 160.3 / 149.9, 884 736 163.2 / 148.1;
# N = 1000 125.3 / 124.9. Smaller systems keep the Morton numbering (and their bits).
LEXICOGRAPHIC_MIN_PARTICLES = 65536
CURVES = ("morton", "lexicographic")


def numbering_curve(n: int) -> str:
    """The order `random_placement` numbers n particles in (performance only)."""
    return "lexicographic" if n >= LEXICOGRAPHIC_MIN_PARTICLES else "morton"


def spatial_order(x: np.ndarray, box: float, cell: float = 1.0,
                  curve: str | None = None) -> np.ndarray:
    """Permutation numbering particles by their cell of side ~`cell`, the cells taken along
    `curve`: "morton" (Z-curve) or "lexicographic" (x, then y, then z); None: by size
    (`numbering_curve`). Ties within a cell keep their input order.

    Neighbours then have nearby indices, so the pair loop reads positions and velocities from
    a few cache lines instead of all over memory (the cost per particle-step stays flat up to
    large N), and the half list's rows are of similar length."""
    curve = numbering_curve(x.shape[0]) if curve is None else curve
    if curve not in CURVES:
        raise ValueError(f"curve = {curve!r}: expected one of {', '.join(CURVES)}")
    ncell = max(1, min(int(box / cell), 2**21))
    c = np.minimum((x / (box / ncell)).astype(np.int64), ncell - 1)
    if curve == "lexicographic":
        key = (c[:, 0] * ncell + c[:, 1]) * ncell + c[:, 2]
    else:
        key = _spread_bits(c[:, 0]) << np.uint64(2) | _spread_bits(c[:, 1]) << np.uint64(1) \
            | _spread_bits(c[:, 2])
    return np.argsort(key, kind="stable")


def random_diameters(count: int, d_min: float, d_max: float, seed: int) -> np.ndarray:
    """Diameters uniform on [d_min, d_max] (the paper: homogeneous distribution, width 3)."""
    rng = np.random.default_rng(seed)
    return rng.uniform(d_min, d_max, size=count)


def random_placement(count: int, d_min: float, d_max: float, phi: float, seed: int,
                     should_stop=None) -> State:
    """Non-overlapping random placement at volume fraction `phi` (<= 0.35) in a cubic box,
    particles numbered along a space-filling order of their cells: Morton below
    `LEXICOGRAPHIC_MIN_PARTICLES`, cell-lexicographic from there on (see `spatial_order`).
    `should_stop()`, asked between compiled calls (~0.4 s), raises Interrupted when true."""
    if phi > 0.35:
        raise ConfigError(f"initial.phi_start = {phi}: random placement needs <= 0.35")
    d = random_diameters(count, d_min, d_max, seed)
    box = float((np.sum(np.pi * d**3 / 6.0) / phi) ** (1.0 / 3.0))
    if box <= 2.0 * d.max():
        raise ConfigError(
            f"particles.count = {count} at phi = {phi} gives a box of {box:.3g}, below twice "
            f"the largest diameter {d.max():.3g}; use more particles or set box.length")
    rng = np.random.default_rng([seed, 1])
    tries = 20000
    x, status = _rsa(d, box, rng, tries, 3 * tries * 4 + 3 * count * 200, should_stop)
    if status != 0:
        raise ConfigError(f"random placement at phi = {phi} failed (code {status}); lower phi_start")
    # particle ids are labels of a random packing: number them along a space-filling curve
    perm = spatial_order(x, box)
    return State(x=np.ascontiguousarray(x[perm]), v=np.zeros((count, 3)), d=d[perm].copy(),
                 box=box, box0=box)


@nb.njit(cache=True, nogil=True)
def _overlap_forces(x, rs_grow, d, box, ncell, head, nxt, f):
    """Forces f = -grad E of the harmonic overlap energy E = sum 1/2 (g rs - r)^2 over pairs
    closer than g rs (rs = (d_i + d_j)/2, g = `rs_grow`), through a linked cell list of
    `ncell`^3 cells (all pairs when ncell < 3). Returns (E, largest (rs - r)/rs, the true
    relative overlap, <= 0 when no pair overlaps)."""
    n = x.shape[0]
    f[:, :] = 0.0
    energy = 0.0
    worst = -1.0
    if ncell >= 3:
        size = box / ncell
        head[:] = -1
        for i in range(n):
            c0 = min(int(x[i, 0] / size), ncell - 1)
            c1 = min(int(x[i, 1] / size), ncell - 1)
            c2 = min(int(x[i, 2] / size), ncell - 1)
            c = (c0 * ncell + c1) * ncell + c2
            nxt[i] = head[c]
            head[c] = i
    for i in range(n):
        if ncell >= 3:
            size = box / ncell
            c0 = min(int(x[i, 0] / size), ncell - 1)
            c1 = min(int(x[i, 1] / size), ncell - 1)
            c2 = min(int(x[i, 2] / size), ncell - 1)
            reach = 27
        else:
            c0 = c1 = c2 = 0
            reach = 1
        for s in range(reach):
            if ncell >= 3:
                a = (c0 + s // 9 - 1) % ncell
                b = (c1 + (s // 3) % 3 - 1) % ncell
                c = (c2 + s % 3 - 1) % ncell
                j = head[(a * ncell + b) * ncell + c]
            else:
                j = i + 1
            while j >= 0 and j < n:
                if j > i:
                    dx = x[i, 0] - x[j, 0]
                    dy = x[i, 1] - x[j, 1]
                    dz = x[i, 2] - x[j, 2]
                    dx -= box * math.floor(dx / box + 0.5)
                    dy -= box * math.floor(dy / box + 0.5)
                    dz -= box * math.floor(dz / box + 0.5)
                    rs = 0.5 * (d[i] + d[j])
                    reach2 = rs * rs_grow
                    r2 = dx * dx + dy * dy + dz * dz
                    if r2 < reach2 * reach2:
                        r = math.sqrt(r2)
                        delta = reach2 - r
                        energy += 0.5 * delta * delta
                        rel = (rs - r) / rs
                        if rel > worst:
                            worst = rel
                        if r > 0.0:
                            g = delta / r
                            f[i, 0] += g * dx
                            f[i, 1] += g * dy
                            f[i, 2] += g * dz
                            f[j, 0] -= g * dx
                            f[j, 1] -= g * dy
                            f[j, 2] -= g * dz
                j = nxt[j] if ncell >= 3 else j + 1
    return energy, worst


# FIRE (Bitzek et al., PRL 97, 170201, 2006) with its published parameters, unit masses; the
# largest step stays below the stability bound 2/sqrt(k_eff) of ~12 unit springs on a particle
FIRE_DT0, FIRE_DT_MAX, FIRE_N_MIN = 0.05, 0.25, 5
FIRE_F_INC, FIRE_F_DEC, FIRE_ALPHA0, FIRE_F_ALPHA = 1.1, 0.5, 0.1, 0.99
# below jamming the overlap energy falls to zero exponentially (~150 steps at phi = 0.5, ~1400
# at 0.63 from uniform random positions); one that has not fallen tenfold in a window of steps
# has settled at a jammed minimum
FIRE_STALL_WINDOW, FIRE_STALL_FACTOR = 5000, 0.1


@nb.njit(cache=True, nogil=True)
def _fire_relax(x, v, f, d, box, ncell, head, nxt, rs_grow, tolerance, fire, iterations):
    """Up to `iterations` FIRE steps minimising the overlap energy of `_overlap_forces` at fixed
    box, stopping as soon as no pair overlaps by more than `tolerance` of its contact
    distance. Resumable: the integrator's state (dt, alpha, steps since P < 0, steps done,
    energy at the last window start) lives in `fire` and v. Returns (status, E, worst
    relative overlap): status 0 (done), 1 (`iterations` used up) or 2 (stalled: E fell less
    than tenfold over the last FIRE_STALL_WINDOW steps)."""
    n = x.shape[0]
    energy, worst = _overlap_forces(x, rs_grow, d, box, ncell, head, nxt, f)
    for _ in range(iterations):
        if worst <= tolerance:
            return 0, energy, worst
        dt, alpha = fire[0], fire[1]
        power = 0.0
        vv = 0.0
        ff = 0.0
        for i in range(n):
            for k in range(3):
                power += f[i, k] * v[i, k]
                vv += v[i, k] * v[i, k]
                ff += f[i, k] * f[i, k]
        if power > 0.0:
            mix = alpha * math.sqrt(vv / ff) if ff > 0.0 else 0.0
            for i in range(n):
                for k in range(3):
                    v[i, k] = (1.0 - alpha) * v[i, k] + mix * f[i, k]
            if fire[2] > FIRE_N_MIN:
                dt = min(dt * FIRE_F_INC, FIRE_DT_MAX)
                alpha *= FIRE_F_ALPHA
            fire[2] += 1.0
        else:
            v[:, :] = 0.0
            dt *= FIRE_F_DEC
            alpha = FIRE_ALPHA0
            fire[2] = 0.0
        fire[0], fire[1] = dt, alpha
        for i in range(n):
            for k in range(3):
                v[i, k] += dt * f[i, k]
                xi = x[i, k] + dt * v[i, k]
                xi -= box * math.floor(xi / box)
                x[i, k] = xi if xi < box else 0.0
        fire[3] += 1.0
        energy, worst = _overlap_forces(x, rs_grow, d, box, ncell, head, nxt, f)
        if fire[3] % FIRE_STALL_WINDOW == 0.0:
            if fire[4] > 0.0 and energy > FIRE_STALL_FACTOR * fire[4] and worst > tolerance:
                return 2, energy, worst
            fire[4] = energy
    return (0 if worst <= tolerance else 1), energy, worst


# particle-iterations per compiled minimisation call (~1 us each on the reference machine: ~0.3 s
# a call), so that a stop request is answered between calls; and the iteration budget of the
# whole minimisation (N = 1000 at phi = 0.5: ~150 iterations, 0.14 s)
FIRE_BATCH = 1 << 18
FIRE_MAX_ITERATIONS = 200000


def _remove_overlaps(x, d, box, tolerance, should_stop=None):
    """Minimise the harmonic overlap energy of positions `x` (changed in place) at fixed box
    until no pair overlaps by more than `tolerance` of its contact distance; the energy is
    that of diameters grown by (1 + tolerance), so the minimisation aims at small gaps.
    Returns (iterations, worst relative overlap); the result does not depend on FIRE_BATCH.
    Raises ConfigError when FIRE_MAX_ITERATIONS do not get there (a jammed volume fraction)."""
    n = x.shape[0]
    grow = 1.0 + tolerance
    ncell = int(box / (grow * d.max()))
    ncell = ncell if ncell >= 3 else 1
    head = np.full(ncell**3, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    v = np.zeros_like(x)
    f = np.zeros_like(x)
    fire = np.array([FIRE_DT0, FIRE_ALPHA0, 0.0, 0.0, 0.0])
    batch = max(1, FIRE_BATCH // max(n, 1))
    while True:
        if should_stop is not None and should_stop():
            raise Interrupted("stopped during the random placement (nothing to save); rerun "
                              "to start again")
        left = FIRE_MAX_ITERATIONS - int(fire[3])
        status, energy, worst = _fire_relax(x, v, f, d, box, ncell, head, nxt, grow, tolerance,
                                            fire, min(batch, left))
        if status == 0:
            return int(fire[3]), float(worst)
        if status == 2 or int(fire[3]) >= FIRE_MAX_ITERATIONS:
            raise ConfigError(
                f"random placement: overlaps still {worst:.3g} of the contact distance after "
                f"{int(fire[3])} minimisation steps (allowed: initial.overlap_tolerance "
                f"= {tolerance:g}); the volume fraction is too close to jamming for "
                "'placement: random': lower initial.phi or use 'placement: compress'")


def overlap_free_placement(count: int, d_min: float, d_max: float, phi: float, seed: int,
                           tolerance: float = 1e-6, should_stop=None) -> tuple[State, dict]:
    """Random placement directly at volume fraction `phi` (also above the ~0.38 limit of random
    sequential addition): uniform random positions, then the harmonic overlap energy minimised
    at fixed box (FIRE) until no pair overlaps by more than `tolerance` of its contact
    distance. Diameters as `random_placement` draws them for the same seed; velocities zero;
    particles numbered as there (`spatial_order`). Bit for bit repeatable from the seed.
    Returns (State, {"iterations", "max_overlap"}), max_overlap the largest remaining relative
    overlap (0 when no pair touches). `should_stop()`, asked between compiled calls, raises
    Interrupted when true."""
    d = random_diameters(count, d_min, d_max, seed)
    box = float((np.sum(np.pi * d**3 / 6.0) / phi) ** (1.0 / 3.0))
    if box <= 2.0 * d.max():
        raise ConfigError(
            f"particles.count = {count} at phi = {phi} gives a box of {box:.3g}, below twice "
            f"the largest diameter {d.max():.3g}; use more particles or set box.length")
    rng = np.random.default_rng([seed, 2])
    x = rng.random((count, 3)) * box
    x[x >= box] = 0.0
    iterations, worst = _remove_overlaps(x, d, box, tolerance, should_stop)
    perm = spatial_order(x, box)
    state = State(x=np.ascontiguousarray(x[perm]), v=np.zeros((count, 3)), d=d[perm].copy(),
                  box=box, box0=box, w=np.zeros((count, 3)))
    return state, {"iterations": iterations, "max_overlap": max(0.0, worst)}


PLACEMENTS = ("compress", "random")
KINETIC_STATES = ("as_compressed", "quenched", "relaxed")
RELAX_STOPS = ("ek_ep", "ek", "duration")
PREPARATION_KEYS = ("placement", "kinetic", "relax_until", "relax_max_duration",
                    "overlap_tolerance")
DEFAULT_OVERLAP_TOLERANCE = 1e-6
DEFAULT_RELAX_MAX_DURATION = 1e4


def preparation_options(init: dict) -> dict:
    """The preparation a scene's `initial` block asks for, with defaults (placement compress,
    kinetic as_compressed, overlap_tolerance 1e-6, relax_max_duration 1e4); ConfigError naming
    the key, its value and what is allowed for a key that does not fit the others."""
    given = [k for k in PREPARATION_KEYS if k in init]
    if "phi" not in init:
        if given:
            start = "file" if "file" in init else "restart"
            raise ConfigError(f"key 'initial.{given[0]}' = {init[given[0]]!r} applies to a random "
                              f"start (initial.phi) only, not to initial.{start}; remove it")
        return {}
    placement = init.get("placement", "compress")
    kinetic = init.get("kinetic", "as_compressed")
    for key, value, allowed in (("placement", placement, PLACEMENTS),
                                ("kinetic", kinetic, KINETIC_STATES)):
        if value not in allowed:
            raise ConfigError(f"key 'initial.{key}' has value {value!r}; allowed: one of "
                              f"{', '.join(allowed)}")
    if "overlap_tolerance" in init and placement != "random":
        raise ConfigError(f"key 'initial.overlap_tolerance' = {init['overlap_tolerance']} "
                          f"applies to 'placement: random' only (placement is {placement!r}); "
                          "remove it or set placement: random")
    if placement == "compress" and "phi_start" in init and float(init["phi"]) <= float(
            init["phi_start"]):
        raise ConfigError(f"key 'initial.phi' = {init['phi']} must be above initial.phi_start = "
                          f"{init['phi_start']} (placement: compress compresses from phi_start to "
                          "phi); raise phi, lower phi_start or set placement: random")
    tolerance = float(init.get("overlap_tolerance", DEFAULT_OVERLAP_TOLERANCE))
    if not 0.0 < tolerance <= 0.01:
        raise ConfigError(f"key 'initial.overlap_tolerance' has value {tolerance}; allowed: "
                          "> 0 and <= 0.01")
    opts = {"placement": placement, "kinetic": kinetic, "overlap_tolerance": tolerance}
    if kinetic != "relaxed":
        for key in ("relax_until", "relax_max_duration"):
            if key in init:
                raise ConfigError(f"key 'initial.{key}' = {init[key]!r} applies to 'kinetic: "
                                  f"relaxed' only (kinetic is {kinetic!r}); remove it or set "
                                  "kinetic: relaxed")
        return opts
    until = init.get("relax_until")
    if not isinstance(until, dict) or len(until) != 1 or next(iter(until)) not in RELAX_STOPS:
        raise ConfigError(f"key 'initial.kinetic' = 'relaxed' needs 'initial.relax_until' with "
                          f"exactly one of {', '.join(RELAX_STOPS)} (got {until!r})")
    (kind, target), = until.items()
    if not float(target) > 0.0:
        raise ConfigError(f"key 'initial.relax_until.{kind}' has value {target!r}; allowed: > 0")
    if kind == "duration" and "relax_max_duration" in init:
        raise ConfigError(f"key 'initial.relax_max_duration' = {init['relax_max_duration']} "
                          "bounds a relax_until ek_ep or ek threshold; with relax_until."
                          "duration leave it out")
    longest = float(init.get("relax_max_duration", DEFAULT_RELAX_MAX_DURATION))
    if not longest > 0.0:
        raise ConfigError(f"key 'initial.relax_max_duration' has value {longest}; allowed: > 0")
    return {**opts, "relax_until": {kind: float(target)}, "relax_max_duration": longest}


def state_from_csv(path, box: float) -> State:
    """Particles from a CSV with header x,y,z,d[,vx,vy,vz,wx,wy,wz]."""
    try:
        df = pd.read_csv(path)
    except pd.errors.EmptyDataError:
        raise ConfigError(f"{path}: the file is empty (expected a header "
                          f"{','.join(CSV_COLUMNS)} and one row per particle)") from None
    if df.empty:
        raise ConfigError(f"{path}: no particles (a header and no rows; expected one row per "
                          "particle)")
    missing = [c for c in ("x", "y", "z", "d") if c not in df.columns]
    if missing:
        raise ConfigError(f"{path}: missing column(s) {', '.join(missing)} "
                          f"(expected header {','.join(CSV_COLUMNS)})")
    unknown = [c for c in df.columns if c not in CSV_COLUMNS]
    if unknown:
        raise ConfigError(f"{path}: unknown column(s) {', '.join(unknown)} "
                          f"(allowed: {','.join(CSV_COLUMNS)})")
    for c in CSV_COLUMNS[4:]:
        if c not in df.columns:
            df[c] = 0.0
    arr = df[list(CSV_COLUMNS)].to_numpy(dtype=np.float64)
    if not np.isfinite(arr).all():
        row = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ConfigError(f"{path}: non-finite value in row {row + 2}")
    if (arr[:, 3] <= 0).any():
        row = int(np.argmax(arr[:, 3] <= 0))
        raise ConfigError(f"{path}: diameter d must be > 0 (row {row + 2})")
    x = np.mod(arr[:, 0:3], box)
    x[x >= box] = 0.0
    return State(x=np.ascontiguousarray(x), v=arr[:, 4:7].copy(), w=arr[:, 7:10].copy(),
                 d=arr[:, 3].copy(), box=float(box), box0=float(box))
