"""The DEM driver: state, time stepping under isotropic strain control, protocol and outputs.

Kinematics. The box length follows L = L0 exp(-strain) with d(strain)/dt = strain_rate (the
true strain rate, the same in x, y and z). Positions are remapped affinely every step and the
stored velocities are the non-affine (peculiar) ones, so E_k = sum m v^2 / 2 is the non-affine
kinetic energy computed directly. Contact kinematics include the affine relative velocity
-strain_rate (x_i - x_j). Integration is velocity Verlet (second order for the elastic forces;
the velocity-dependent forces use the half-step velocity, first order).

The physics lives in the generated kernels; this module schedules them and never does I/O: it
hands series rows and frames to a sink (see `packings.io`).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from typing import Protocol

import numba as nb
import numpy as np

from packings.config import ConfigError
from packings.dem import neighbors as nbr
from packings.dem.geometry import separation
from packings.dem.kernels import RECORD, compile_kernels, describe
from packings.dem.runtime import ThreadGovernor, check_threading_layer, choose_threads
from packings.dem.scene import Scene, sphere_mass

SERIES_COLUMNS = (
    "step", "t", "strain", "strain_rate", "stage", "L", "phi", "p", "p_contact", "p_kinetic",
    "ek", "er", "ep_n", "ep_t", "ep", "ea", "n_contacts", "c", "c_star", "rattler_fraction",
    "p_slide", "max_overlap",
)


# An overlap of a quarter of the contact distance is far beyond the small-deformation regime of
# the linear contact model (the paper works at ~2 % deformation): treat it as a blow-up.
MAX_RELATIVE_OVERLAP = 0.25


class NumericalError(RuntimeError):
    """The state became non-finite or unphysical; the message names particle, step, quantity."""


@dataclass
class State:
    """Everything needed to continue a run bit for bit."""

    x: np.ndarray
    v: np.ndarray
    d: np.ndarray
    box: float
    box0: float
    w: np.ndarray | None = None
    strain: float = 0.0
    t: float = 0.0
    step: int = 0
    force: np.ndarray | None = None
    torque: np.ndarray | None = None
    virial: np.ndarray | None = None  # (N,) per-particle contact virial sum f_n r
    pairs: np.ndarray | None = None  # (M, 2) contacts carrying a tangential spring
    springs: np.ndarray | None = None  # (M, 3)
    sliding: np.ndarray | None = None  # (M,)

    @property
    def n(self) -> int:
        return self.x.shape[0]

    def phi(self) -> float:
        return float(np.sum(np.pi * self.d**3 / 6.0) / self.box**3)


class Sink(Protocol):
    def start(self, meta: dict, d: np.ndarray) -> None: ...
    def series(self, row: dict) -> None: ...
    def frame(self, frame: dict) -> None: ...
    def close(self) -> None: ...


@dataclass
class MemorySink:
    """Keeps outputs in memory (tests, small runs)."""

    meta: dict = field(default_factory=dict)
    rows: list = field(default_factory=list)
    frames: list = field(default_factory=list)

    def start(self, meta, d):
        self.meta = dict(meta)
        self.d = d.copy()

    def series(self, row):
        self.rows.append(dict(row))

    def frame(self, frame):
        self.frames.append({k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in frame.items()})

    def close(self):
        pass


@nb.njit(cache=True)
def contact_stats(x, rad, box, nstart, nj, canon, hist, slide, kn, kt, has_hist, counts):
    """Contacts, energies and sliding count over the list (in canonical pair order, `canon`);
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
            dx, dy, dz = separation(x, i, j, box, inv_box)
            rs = rad[i] + rad[j]
            r2 = dx * dx + dy * dy + dz * dz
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
            dx, dy, dz = separation(x, i, j, box, inv_box)
            rs = rad[i] + rad[j]
            if dx * dx + dy * dy + dz * dz < rs * rs:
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
            dx, dy, dz = separation(x, i, j, box, inv_box)
            rs = rad[i] + rad[j]
            r2 = dx * dx + dy * dy + dz * dz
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


def _interval_steps(spec: dict | None, dt: float, rate: float, what: str) -> int | None:
    if not spec:
        return None
    (kind, value), = spec.items()
    if kind == "steps":
        return int(value)
    if kind == "duration":
        return max(1, int(round(value / dt)))
    if kind == "strain":
        if rate == 0.0:
            return max(1, int(round(value / dt)))  # no strain accrues: fall back to time
        return max(1, int(round(value / (abs(rate) * dt))))
    raise ConfigError(f"output: unknown interval '{kind}' in {what}")


# Work units of the pair kernel: rows of the half list grouped into this many blocks of about
# equal pair counts. Rows are not equally long (a particle owns its partners of higher index), so
# splitting by particles would give the first thread most of the pairs.
PAIR_BLOCKS = 64
# rows per block of the fused sweep: a block's pair and particle data (~0.5 kB per particle)
# stay in a core's L2 cache between its pair pass and its finish
SWEEP_BLOCK = 2048
# The fused sweep pays off once the data outgrow the caches. With one thread it is ahead from a
# few thousand particles on: every particle is finished inside the sweep, with no stored pair
# forces to gather (session 5, mu = 0.1, best of 8 runs, ns per particle-step, separate against
# fused: N = 1000 128-131 / 145-147, 2048 150-152 / 158-159, 4096 164-165 / 158-163,
# 8192 165-166 / 163-164; mu = 0, N = 4096: 94 / 83). With two threads it is slower below
# SWEEP_MIN_PARTICLES (N = 4096: 97-101 against 86-90 ns): the particles near the other thread's
# half (28 % at N = 4096) are finished late, by a gather. Same bits either way.
SWEEP_MIN_PARTICLES = 16384
SWEEP_MIN_PARTICLES_ONE_THREAD = 4096


def use_sweep(n: int, threads: int) -> bool:
    """Whether `advance` runs the fused sweep (performance only: the same bits either way)."""
    return n >= (SWEEP_MIN_PARTICLES_ONE_THREAD if threads == 1 else SWEEP_MIN_PARTICLES)


# Two-part list rows make the pair loop's contact test predictable. Up to ~5000 list entries
# the branch predictor learns the plain rows' pattern anyway, and the two-part kernel's two
# extra arguments cost ~5 % of the default loading (session 7, one thread, mu = 0.1, plain
# against two-part rows; jammed: `bench_dem.py --rows`, loading: the default load scene cut at
# phi = 0.70): N = 1000 jammed the same, loading 73.0-73.2 s against 76.2-77.5 s;
# N = 2048 jammed 141-143 against 135-136 ns, loading 179.3-180.4 s against 175.8-177.1 s;
# N = 4096 jammed 152-156 against 140-146 ns. Sizes between 1000 and 2048 were not measured.
SPLIT_ROWS_MIN_PARTICLES = 2048


def use_split_rows(n: int) -> bool:
    """Whether the list rows are stored in two parts (performance only: the same bits)."""
    return n >= SPLIT_ROWS_MIN_PARTICLES


def balanced_blocks(nstart: np.ndarray, nblocks: int = PAIR_BLOCKS) -> np.ndarray:
    """Row boundaries [0, ..., n] splitting the half list into blocks of about equal pairs."""
    n = nstart.shape[0] - 1
    m = int(nstart[-1])
    if n == 0:
        return np.zeros(1, dtype=np.int64)
    targets = np.linspace(0.0, m, min(nblocks, n) + 1)[1:-1]
    inner = np.searchsorted(nstart, targets, side="left")
    return np.unique(np.concatenate(([0], inner, [n]))).astype(np.int64)


def sweep_plan(nstart: np.ndarray, first_partner: np.ndarray, nchunks: int,
               block: int = SWEEP_BLOCK):
    """Plan of the fused force sweep: `nchunks` chunks of about equal pair counts, each cut into
    row blocks of at most `block` particles (chunks[c]..chunks[c+1] index `sblocks`). A particle
    is `ready` when its first reverse partner lies in its own chunk; the others are `late`."""
    n = nstart.shape[0] - 1
    bounds = balanced_blocks(nstart, max(1, nchunks))
    sblocks = [0]
    chunks = [0]
    chunk_lo = np.zeros(n, dtype=np.int64)
    for lo, hi in zip(bounds[:-1], bounds[1:], strict=True):
        chunk_lo[lo:hi] = lo
        cuts = np.linspace(lo, hi, max(1, -(-(hi - lo) // block)) + 1).round().astype(np.int64)
        sblocks.extend(int(c) for c in cuts[1:])
        chunks.append(len(sblocks) - 1)
    ready = first_partner >= chunk_lo
    late = np.flatnonzero(~ready).astype(np.int64)
    return (np.array(chunks, dtype=np.int64), np.array(sblocks, dtype=np.int64), ready, late)


# Relative cost of finishing a particle whose reverse partners were computed by another thread
# (its stored pair forces are fetched from that core): measured at N = 4096 with 2 threads,
# session 5, 14.1 against 10.3 ns per particle-step for the two halves with 1133 such particles
# in the second (alpha = 0.67); balancing with it took the finish from 14.5 to 12.8-13.1 ns.
LATE_FINISH_WEIGHT = 1.67


def particle_blocks(ready: np.ndarray, nblocks: int, late_weight: float = LATE_FINISH_WEIGHT):
    """Particle boundaries [0, ..., n] of `nblocks` blocks of about equal finishing cost (one per
    thread, for the per-particle passes): a particle not `ready` (see `sweep_plan`) weighs
    `late_weight`, the others 1. Performance only: any split gives the same bits."""
    n = ready.shape[0]
    if n == 0 or nblocks <= 1:
        return np.array([0, n], dtype=np.int64)
    cost = np.cumsum(np.where(ready, 1.0, late_weight))
    targets = cost[-1] * np.arange(1, nblocks) / nblocks
    inner = np.searchsorted(cost, targets, side="left") + 1
    return np.unique(np.concatenate(([0], np.minimum(inner, n), [n]))).astype(np.int64)


class Simulation:
    """Time stepping of one state with one compiled effect set."""

    def __init__(self, scene: Scene, state: State, threads: int | None = None,
                 effects: dict[str, str] | None = None, parallel: bool = True,
                 split_rows: bool | None = None):
        self.scene = scene
        self.effects = dict(effects or scene.effects)
        # list rows as [apart | touching] parts (nbr.partition_rows) with the kernel that expects
        # them, or one sorted part per row with the plain kernel. Performance only: the same
        # bits either way. None: by size (use_split_rows)
        self.split_rows = use_split_rows(state.n) if split_rows is None else bool(split_rows)
        check_threading_layer()
        self.kernels = compile_kernels(self.effects, parallel=parallel,
                                       split_rows=self.split_rows)
        # the scene's or the caller's count, else by size (runtime.choose_threads); a count
        # that was not asked for is adapted to the machine's load during a run (ThreadGovernor)
        self.threads = choose_threads(state.n, threads)
        self.threads_requested = threads is not None
        nb.set_num_threads(self.threads)
        self.state = state
        n = state.n
        d = np.ascontiguousarray(state.d, dtype=np.float64)
        self.rad = 0.5 * d
        self.d_max = float(d.max())
        rho = scene.density
        mass = sphere_mass(d, rho)
        self.mass = mass
        self.total_mass = float(mass.sum())
        self.inv_m = 1.0 / mass
        self.particle_volume = float(np.sum(np.pi * d**3 / 6.0))
        self.dt, self.tc_min = scene.time_step(float(d.min()))
        self.rotation = self.kernels.rotation
        self.history = self.kernels.history
        self.prm = self.kernels.pack_params(scene.params())
        self.kn = float(scene.contact["kn"])
        self.kt = float(scene.contact.get("kt", 0.0))
        self.mu = float(scene.contact.get("mu", 0.0))
        zero3 = np.zeros((0, 3))
        if self.rotation:
            inertia = mass * d**2 / 10.0
            self.inv_i = 1.0 / inertia
            self.inertia = inertia
            if state.w is None or state.w.shape != (n, 3):
                state.w = np.zeros((n, 3))
            self.torque = np.zeros((n, 3)) if state.torque is None else state.torque.copy()
        else:
            self.inv_i = np.zeros(0)
            self.inertia = np.zeros(0)
            self.torque = zero3
            if state.w is not None and np.any(state.w):
                # rotation without torque is free spinning that feeds back into nothing
                state.w = np.zeros((n, 3))
        self.w = state.w if self.rotation else zero3
        self.skin = float(scene.raw["neighbor"]["skin"])
        self._check_box(state.box)
        self.force = np.zeros((n, 3)) if state.force is None else state.force.copy()
        self.records = np.zeros(0)
        self.virp = np.zeros(n) if state.virial is None else state.virial.copy()
        self.disp2 = np.zeros(n)
        self.counts = np.zeros(n, dtype=np.int64)
        self.rebuilds = 0
        self.sweep: bool | None = None  # None: chosen by size and thread count (use_sweep)
        self.clock = np.array([state.t, state.strain, state.box, state.box0, state.box, state.step],
                              dtype=np.float64)
        self._build(initial=True)
        if state.pairs is not None and self.history and len(state.pairs):
            missing = load_springs(
                self.nstart, self.nj, state.pairs.astype(np.int64), state.springs,
                state.sliding.astype(np.bool_), self.hist, self.slide,
            )
            if missing:
                raise NumericalError(f"restart: {missing} stored contacts are not in the list")
        self._check_values_finite()  # a bad input is named before it spreads to neighbours
        if state.force is None:
            self._forces(0.0, 0.0)  # initial forces without changing springs or velocities

    # ---------------------------------------------------------------------------------------
    def _check_box(self, box: float) -> None:
        if box <= 2.0 * self.d_max:
            raise NumericalError(
                f"box length L = {box:.6g} is not above twice the largest diameter "
                f"({2 * self.d_max:.6g}): periodic images would touch twice"
            )
        self.skin_eff = min(self.skin, 0.5 * box - self.d_max - 1e-9 * box)

    def _build(self, initial: bool = False) -> None:
        st = self.state
        nstart, nj = nbr.build_list(st.x, self.rad, st.box, self.skin_eff)
        if self.split_rows:
            nj, csplit, canon = nbr.partition_rows(st.x, self.rad, st.box, nstart, nj)
        else:  # one part per row (sorted by j): csplit = row start, canon = identity
            csplit = nstart[:-1].copy()
            canon = np.arange(nj.shape[0], dtype=nbr.index_dtype(nj.shape[0]))
        m = nj.shape[0]
        if self.history:
            hist = np.zeros((m, 3))
            slide = np.zeros(m, dtype=np.bool_)
            if not initial:
                nbr.transfer_history(self.nstart, self.nj, self.canon, self.hist, self.slide,
                                     nstart, nj, canon, hist, slide)
            self.hist, self.slide = hist, slide
        else:
            self.hist = np.zeros((0, 3))
            self.slide = np.zeros(0, dtype=np.bool_)
        self.nstart, self.nj, self.csplit, self.canon = nstart, nj, csplit, canon
        self.rstart, self.rk = nbr.reverse_index(nstart, nj, st.n)
        self.blocks = balanced_blocks(nstart)
        self._plan_sweep()
        self.fpair = np.zeros((m, 3))
        self.tpj = np.zeros((m, 3)) if self.rotation else np.zeros((0, 3))
        self.sref = st.x / st.box
        self.box_ref = st.box
        self.clock[4] = st.box
        self.rebuilds += 0 if initial else 1

    def _plan_sweep(self) -> None:
        """Chunks (one per thread, equal pair counts) of cache-sized row blocks for `sweep`, and
        which particles it can finish inside their chunk (performance only: any plan gives
        the same bits)."""
        self._sweep_threads = nb.get_num_threads()
        first = nbr.first_reverse_partner(self.nstart, self.nj, self.state.n)
        self.chunks, self.sblocks, self.ready, self.late = sweep_plan(
            self.nstart, first, self._sweep_threads)
        self.pblocks = particle_blocks(self.ready, self._sweep_threads)
        self.bmax = np.zeros(self.pblocks.shape[0] - 1)

    @property
    def fused(self) -> bool:
        """Whether steps run as the fused sweep (`sweep` forces the choice; the same bits)."""
        if self.sweep is not None:
            return self.sweep
        return use_sweep(self.state.n, nb.get_num_threads())

    @fused.setter
    def fused(self, value: bool | None) -> None:
        self.sweep = value

    def _records(self) -> np.ndarray:
        """The fused sweep's per-particle records, 128-byte aligned (empty when not fused)."""
        want = self.state.n * RECORD if self.fused else 0
        if self.records.shape[0] != want:
            buf = np.zeros(want + RECORD)
            skip = (-buf.ctypes.data // 8) % RECORD
            self.records = buf[skip:skip + want]
        return self.records

    def _list_valid(self) -> bool:
        st = self.state
        moved = st.box * math.sqrt(float(self.disp2.max())) if st.n else 0.0
        shrink = st.box / self.box_ref
        return shrink * (self.d_max + self.skin_eff) - 2.0 * moved >= self.d_max

    def _forces(self, erate: float, dt: float) -> None:
        st = self.state
        k = self.kernels
        k.pair_forces(st.x, st.v, self.w, self.rad, st.box, erate, dt, self.blocks, self.nstart,
                      self.nj, *k.row_args(self.csplit, self.canon), self.hist, self.slide,
                      self.fpair, self.tpj, self.force, self.torque, self.virp, self.prm)
        k.finish_forces(st.v, self.w, self.rad, self.inv_m, self.inv_i, self.rstart, self.rk,
                        self.fpair, self.tpj, self.force, self.torque, self.prm, dt, self.pblocks)

    def _sync_state(self) -> None:
        st, c = self.state, self.clock
        st.t, st.strain, st.box, st.step = float(c[0]), float(c[1]), float(c[2]), int(c[5])

    def advance(self, nsteps: int, erate: float, p_target: float = 0.0) -> tuple[int, int]:
        """Up to `nsteps` velocity-Verlet steps at true strain rate `erate` (positive
        compresses), in compiled code. Stops early (status 2) at the first step whose pressure
        reaches `p_target` > 0. Returns (steps done, status)."""
        k = self.kernels
        if nb.get_num_threads() != self._sweep_threads:
            self._plan_sweep()
        done = 0
        while done < nsteps:
            n_done, status = k.advance(
                nsteps - done, erate, p_target, self.clock, self.state.x, self.state.v, self.w,
                self.rad, self.mass, self.inv_m, self.inv_i, self.force, self.torque, self.sref,
                self.disp2, self.fused, self._records(), self.blocks, self.chunks, self.sblocks,
                self.ready, self.late, self.nstart, self.nj, *k.row_args(self.csplit, self.canon),
                self.rstart, self.rk, self.hist, self.slide, self.fpair, self.tpj, self.virp,
                self.prm, self.dt, self.d_max, self.skin_eff, self.pblocks, self.bmax)
            done += n_done
            self._sync_state()
            if status == 1:  # the list expired before this step's forces: rebuild, then forces
                self._check_box(self.state.box)
                self._build()
                self._forces(erate, self.dt)
                if p_target > 0.0 and sum(self.pressure()) >= p_target:
                    return done, 2
            elif status == 2:
                return done, 2
        return done, 0

    def step(self, erate: float) -> None:
        """One velocity-Verlet step at true strain rate `erate`."""
        self.advance(1, erate)

    # ---------------------------------------------------------------------------------------
    def pressure(self) -> tuple[float, float]:
        st = self.state
        p_contact, p_kinetic = self.kernels.pressure_parts(self.virp, self.mass, st.v, st.box)
        return float(p_contact), float(p_kinetic)

    def observe(self, erate: float, stage: int) -> dict:
        """Series row: energies, pressure, coordination, sliding fraction."""
        st = self.state
        self.check_finite()
        m, ep_n, ep_t, n_slide, max_ov = contact_stats(
            st.x, self.rad, st.box, self.nstart, self.nj, self.canon, self.hist, self.slide,
            self.kn, self.kt, self.history, self.counts)
        if max_ov > MAX_RELATIVE_OVERLAP:
            self._report_overlap()
        v2 = np.einsum("ij,ij->i", st.v, st.v)
        ek = 0.5 * float(np.sum(self.mass * v2))
        er = 0.5 * float(np.sum(self.inertia * np.einsum("ij,ij->i", self.w, self.w))) \
            if self.rotation else 0.0
        vol = st.box**3
        p_contact, p_kinetic = self.pressure()
        n = st.n
        rattlers = int(np.count_nonzero(self.counts < 4))
        c = 2.0 * m / n
        phi_r = rattlers / n
        if m == 0:
            p_slide = 0.0
        elif not self.history:
            p_slide = 1.0  # mu = 0: every contact is at its (zero) Coulomb limit
        else:
            p_slide = n_slide / m
        return {
            "step": st.step, "t": st.t, "strain": st.strain, "strain_rate": erate,
            "stage": stage, "L": st.box, "phi": self.particle_volume / vol,
            "p": p_contact + p_kinetic, "p_contact": p_contact, "p_kinetic": p_kinetic,
            "ek": ek, "er": er, "ep_n": ep_n, "ep_t": ep_t, "ep": ep_n + ep_t,
            "ea": 0.5 * self.total_mass * (erate * st.box / 2.0) ** 2,
            "n_contacts": m, "c": c, "c_star": c / (1.0 - phi_r) if phi_r < 1.0 else 0.0,
            "rattler_fraction": phi_r, "p_slide": p_slide, "max_overlap": max_ov,
        }

    def _report_overlap(self) -> None:
        fr = self.frame(-1, "check")
        rs = 0.5 * (self.state.d[fr["pairs"][:, 0]] + self.state.d[fr["pairs"][:, 1]])
        rel = 1.0 - np.linalg.norm(fr["branch"], axis=1) / rs
        k = int(np.argmax(rel))
        i, j = (int(a) for a in fr["pairs"][k])
        raise NumericalError(
            f"overlap of particles {i} and {j} is {rel[k]:.3g} of their contact distance at step "
            f"{self.state.step} (allowed < {MAX_RELATIVE_OVERLAP}): far outside the soft-sphere "
            "regime (initial overlaps, or too fast a compression / too large a time step)")

    def _check_values_finite(self) -> None:
        st = self.state
        for name, arr in (("position", st.x), ("velocity", st.v), ("force", self.force),
                          ("angular velocity", self.w)):
            if arr.size and not np.isfinite(arr).all():
                bad = np.argwhere(~np.isfinite(arr))[0]
                raise NumericalError(
                    f"non-finite {name} of particle {int(bad[0])} at step {st.step} "
                    f"(t = {st.t:.6g}); check the time step and the initial overlaps"
                )

    def check_finite(self) -> None:
        """Raise NumericalError naming the particle and step on non-finite values or a
        blow-up (a particle moving more than a tenth of a diameter per step)."""
        self._check_values_finite()
        st = self.state
        if self.fpair.size:
            vmax = float(np.abs(st.v).max()) if st.n else 0.0
            if vmax * self.dt > 0.1 * self.d_max:
                i = int(np.abs(st.v).max(axis=1).argmax())
                raise NumericalError(
                    f"velocity of particle {i} moves it {vmax * self.dt:.3g} per step at step "
                    f"{st.step}: the run is blowing up (huge overlaps or too large a time step)"
                )

    def frame(self, stage: int, reason: str) -> dict:
        st = self.state
        pairs, fn, ft, branch, spring, sliding = contact_table(
            st.x, self.rad, st.box, self.nstart, self.nj, self.canon, self.fpair, self.hist,
            self.slide, self.history)
        w = self.w if self.rotation else np.zeros((st.n, 3))
        torque = self.torque if self.rotation else np.zeros((st.n, 3))
        return {
            "step": st.step, "t": st.t, "strain": st.strain, "L": st.box, "L0": st.box0,
            "stage": stage, "reason": reason, "phi": self.particle_volume / st.box**3,
            "x": st.x, "v": st.v, "omega": w, "force": self.force, "torque": torque,
            "virial": self.virp,
            "pairs": pairs, "fn": fn, "ft": ft, "branch": branch, "spring": spring,
            "sliding": sliding,
        }

    def export_state(self) -> State:
        st = self.state
        fr = self.frame(-1, "export")
        return State(x=st.x.copy(), v=st.v.copy(), d=st.d.copy(), box=st.box, box0=st.box0,
                     w=fr["omega"].copy(), strain=st.strain, t=st.t, step=st.step,
                     force=self.force.copy(), torque=fr["torque"].copy(),
                     virial=self.virp.copy(),
                     pairs=fr["pairs"], springs=fr["spring"], sliding=fr["sliding"])


@dataclass
class Progress:
    """Progress lines on stderr every `every_s` seconds: phi, p, steps/s, ETA."""

    every_s: float = 10.0
    stream: object = None
    enabled: bool = True

    def __post_init__(self):
        self.stream = self.stream or sys.stderr
        self.t0 = time.perf_counter()
        self.last = self.t0
        self.step0 = 0

    def begin(self, step: int):
        self.t0 = self.last = time.perf_counter()
        self.step0 = step

    def maybe(self, sim: Simulation, stage: int, frac: float | None, force: bool = False):
        now = time.perf_counter()
        if not self.enabled or (not force and now - self.last < self.every_s):
            return
        self.last = now
        st = sim.state
        done = st.step - self.step0
        rate = done / max(now - self.t0, 1e-9)
        p_c, p_k = sim.pressure()
        eta = ""
        if frac is not None and 0 < frac <= 1 and rate > 0:
            eta = f" ETA {((now - self.t0) / frac - (now - self.t0)):.0f}s"
        print(f"[stage {stage}] step {st.step} t={st.t:.6g} phi={st.phi():.5f} "
              f"p={p_c + p_k:.4e} {rate:.0f} steps/s {rate * st.n:.3g} particle-steps/s{eta}",
              file=self.stream, flush=True)


class Interrupted(Exception):
    """The run stopped at a checkpoint on request (SIGTERM/SIGINT); rerun to continue."""


def run_protocol(sim: Simulation, protocol: list[dict], output: dict, sink: Sink | None,
                 progress: Progress | None = None, stage_offset: int = 0,
                 first_frame: bool = True, resume: dict | None = None,
                 checkpoint=None, governor: ThreadGovernor | None = None) -> dict:
    """Run the stages of `protocol`; series and frames go to `sink`. Returns a summary.

    `resume` ({stage, done, n_steps}) continues inside a stage from a checkpointed state;
    `checkpoint(position)` is called between chunks with the current position and returns
    True to stop the run there (raises Interrupted after the hook has saved the state)."""
    st = sim.state
    progress = progress or Progress(enabled=False)
    # steps per compiled call from the measured cost of a step: a call lasts about
    # runtime.CALL_WALL_S, so a stop request is answered in about that time at any size
    governor = governor or ThreadGovernor(sim.threads, st.n, adapt=not sim.threads_requested)
    wall0 = time.perf_counter()
    steps0 = st.step
    for k, stage in enumerate(protocol):
        if resume is not None and k < int(resume["stage"]):
            continue
        resuming = resume is not None and k == int(resume["stage"])
        idx = stage_offset + k
        erate = float(stage["strain_rate"])
        (kind, target), = stage["until"].items()
        every_series = _interval_steps(output.get("series_every"), sim.dt, erate, "series_every")
        every_frame = _interval_steps(output.get("frames_every"), sim.dt, erate, "frames_every")
        n_steps = None
        if kind == "steps":
            n_steps = int(target)
        elif kind == "duration":
            n_steps = max(1, int(round(target / sim.dt)))
        elif kind == "strain":
            n_steps = max(1, int(math.ceil(target / (abs(erate) * sim.dt) - 1e-9)))
        elif kind == "phi" and resuming:
            n_steps = int(resume["n_steps"])
        elif kind == "phi":
            phi_now = st.phi()
            if (erate > 0) != (target > phi_now):
                raise ConfigError(
                    f"protocol.{idx}: 'until: phi = {target}' cannot be reached from phi = "
                    f"{phi_now:.5f} at strain_rate {erate} (volume fractions out of order)")
            strain_needed = math.log(target / phi_now) / 3.0
            n_steps = max(1, int(math.ceil(strain_needed / (erate * sim.dt) - 1e-9)))
        if sink is not None and not resuming:
            if k == 0 or every_series:
                sink.series(sim.observe(erate, idx))
            if k == 0 and first_frame:
                sink.frame(sim.frame(idx, "start"))
        progress.begin(st.step)
        done_in_stage = int(resume["done"]) if resuming else 0
        p_target = float(target) if kind == "pressure" else 0.0
        while True:
            if n_steps is not None and done_in_stage >= n_steps:
                break
            threads = governor.threads()
            nb.set_num_threads(threads)
            chunk = governor.steps(threads)
            if n_steps is not None:
                chunk = min(chunk, n_steps - done_in_stage)
            for every in (every_series, every_frame):
                if sink is not None and every:
                    chunk = min(chunk, every - done_in_stage % every)
            t_chunk = time.perf_counter()
            done, status = sim.advance(chunk, erate, p_target)
            governor.record(threads, done, time.perf_counter() - t_chunk)
            done_in_stage += done
            if status == 2:
                break
            if sink is not None:
                if every_series and done_in_stage % every_series == 0:
                    sink.series(sim.observe(erate, idx))
                if every_frame and done_in_stage % every_frame == 0:
                    sink.frame(sim.frame(idx, "interval"))
            if checkpoint is not None and checkpoint(
                    {"stage": k, "done": done_in_stage, "n_steps": n_steps or 0}):
                raise Interrupted(f"stopped at step {st.step} (stage {idx}); rerun to continue")
            if progress.enabled:
                frac = done_in_stage / n_steps if n_steps else None
                progress.maybe(sim, idx, frac)
        sim.check_finite()
        if sink is not None:
            if not (every_series and done_in_stage % every_series == 0):
                sink.series(sim.observe(erate, idx))
            if not (every_frame and done_in_stage % every_frame == 0):
                sink.frame(sim.frame(idx, f"end of stage ({kind})"))
        progress.maybe(sim, idx, 1.0, force=True)
    wall = time.perf_counter() - wall0
    steps = st.step - steps0
    return {"steps": steps, "wall_s": wall, "particle_steps_per_s": steps * st.n / max(wall, 1e-9),
            "rebuilds": sim.rebuilds, "thread_switches": governor.switches,
            "effects": describe(sim.effects)}
