"""`Simulation`: time stepping of one state with one compiled effect set (see `packings.dem.engine`
for the kinematics)."""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from packings.dem import effects as fx
from packings.dem import neighbors as nbr
from packings.dem.kernels import RECORD, NeighbourRows, Particles, WorkPlan, compile_kernels
from packings.dem.observables import (
    MAX_RELATIVE_OVERLAP,
    contact_stats,
    contact_table,
    load_pair_forces,
    load_springs,
)
from packings.dem.plan import balanced_blocks, particle_blocks, sweep_plan, use_split_rows, use_sweep
from packings.dem.runtime import check_threading_layer, choose_threads
from packings.dem.scene import Scene, sphere_mass
from packings.dem.state import NumericalError, State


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
        # E_p of the series: the elastic energies the chosen effects declare
        self.kn, self.kt = fx.elastic_energy_coefficients(self.effects, scene.params())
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
        if state.force is not None and state.pair_force is not None and len(state.pairs):
            # the frame written before the first step reports the stored contact forces
            load_pair_forces(self.nstart, self.nj, state.pairs.astype(np.int64),
                             np.ascontiguousarray(state.pair_force, dtype=np.float64), self.fpair)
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

    def _particles(self) -> Particles:
        st = self.state
        return Particles(st.x, st.v, self.w, self.rad, self.mass, self.inv_m, self.inv_i,
                         self.force, self.torque, self.sref, self.disp2, self._records())

    def _rows(self) -> NeighbourRows:
        return NeighbourRows(self.nstart, self.nj, self.csplit, self.canon, self.rstart, self.rk,
                             self.hist, self.slide, self.fpair, self.tpj, self.virp)

    def _work_plan(self) -> WorkPlan:
        return WorkPlan(self.blocks, self.pblocks, self.bmax, self.chunks, self.sblocks,
                        self.ready, self.late)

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
                nsteps - done, erate, p_target, self.clock, self.fused, self._particles(),
                self._rows(), self._work_plan(), self.prm, self.dt, self.d_max, self.skin_eff)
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

    def check_initial_overlaps(self) -> None:
        """NumericalError naming the pair if the state overlaps beyond the soft-sphere regime
        (checked before a run opens its output)."""
        st = self.state
        *_, max_ov = contact_stats(
            st.x, self.rad, st.box, self.nstart, self.nj, self.canon, self.hist, self.slide,
            self.kn, self.kt, self.history, self.counts)
        if max_ov > MAX_RELATIVE_OVERLAP:
            self._report_overlap()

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
