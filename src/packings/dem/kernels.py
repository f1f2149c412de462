"""Generate and compile the force and integration kernels for exactly the effects of a scene.

The kernel source is assembled from the hooks of the chosen effects (`packings.dem.effects`):
an absent effect emits no line, and state that no effect needs (tangential springs, angular
velocities, torques) is never touched. The generated module is written to a cache folder keyed
by the hash of its source and imported from there, so Numba's on-disk cache (`cache=True`)
makes the compile cost a one-off per effect set and machine.

Determinism: every pair force is computed once; each particle sums its pairs in a canonical
order (reverse partners by increasing index, then its own row of forward partners by increasing
index). Results therefore do not depend on the thread count or on when the neighbour list was
rebuilt.

Predicted contact test: a list row is stored as the pairs apart at the list build, then the
contacts (`packings.dem.neighbors.partition_rows`), each part sorted by partner. The row loop's
one data-dependent branch, contact or not, then sees a run of misses and a run of hits instead of
a random pattern, and is predicted (one thread: N = 4096 153 ns per particle-step against
161 with one part, N = 1000 the same). A contact made since the build lies in the first part and is
met before any contact is summed; that row is then summed in canonical order through `canon`.
Below `plan.SPLIT_ROWS_MIN_PARTICLES` the rows stay one sorted part and the plain kernel is
compiled instead (`split_rows=False`): no second exit, no canonical path, and no `csplit` and
`canon` arguments. Those two unused arguments alone make the N = 1000 default loading 5 %
slower (76.2-77.7 s against 72.8-73.6 s without them, same kernel otherwise).

Locality: within one compiled `advance` call of N >= 4096 particles with one thread (16 384 with
two; `plan.use_sweep`), a step is a single sweep over blocks of rows: the pair forces of a block,
then, for each of its particles that nothing later in the sweep reads, the body terms, second half
kick and the next step's kick and drift. The reverse sums of those particles are scattered by the
rows into their force slot (the order of the rows is the canonical order), the others' are gathered
from stored pair forces. The sweep works on one 128-byte record per particle (position, radius,
velocity, spin, force, torque) and prefetches the record of the partner 32 list entries ahead:
along a space-filling curve a few per cent of the partners lie far away in memory, more of them the
larger N, and without the prefetch each such fetch stalls the pair loop for a full memory latency
(benchmarks/bench_dem.py --scaling, one thread, N = 262144: 165-170 ns per particle-step with
records and prefetch, 217 without). The per-particle arithmetic is exactly that of the separate
passes, so the bits are the same."""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
from collections import namedtuple
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import ModuleType

from packings.dem import contact
from packings.dem import effects as fx

KERNEL_API_VERSION = "12"


def cache_dir() -> Path:
    root = os.environ.get("PACKINGS_CACHE_DIR")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "packings" / "kernels"


# The arrays `advance` works on, in three named bundles (one compiled call per ~0.5 s or per
# list rebuild: a namedtuple costs ~3 us more to dispatch than positional arrays, and nothing
# inside compiled code). Particles: per-particle state and the fused sweep's records;
# NeighbourRows: the half list, its reverse index, springs and per-pair results; WorkPlan: how
# rows and particles are split into blocks and chunks (performance only).
Particles = namedtuple("Particles", "x v w rad mass inv_m inv_i force torque sref disp2 records")
NeighbourRows = namedtuple("NeighbourRows",
                           "nstart nj csplit canon rstart rk hist slide fpair tpj virp")
WorkPlan = namedtuple("WorkPlan", "blocks pblocks bmax chunks sblocks ready late")


@dataclass(frozen=True)
class KernelSet:
    """Compiled kernels of one effect set, and the parameter layout they expect."""

    chosen: tuple[tuple[str, str], ...]
    param_names: tuple[str, ...]
    rotation: bool
    history: bool
    module: ModuleType
    source_path: Path
    split_rows: bool = True  # the row layout the pair loop expects

    def row_args(self, csplit, canon) -> tuple:
        """The list-layout arguments the kernels take after `nj`: none for plain rows."""
        return (csplit, canon) if self.split_rows else ()

    @property
    def pair_forces(self):
        return self.module.pair_forces

    @property
    def finish_forces(self):
        return self.module.finish_forces

    @property
    def kick_drift(self):
        return self.module.kick_drift

    @property
    def advance(self):
        return self.module.advance

    @property
    def pressure_parts(self):
        return self.module.pressure_parts

    def pack_params(self, values: dict[str, float]):
        import numpy as np

        return np.array([float(values[name]) for name in self.param_names], dtype=np.float64)


# The hot kernels index (n, 3) and (m, 3) arrays through flat views with unsigned indices: with
# the row stride a constant and no wrap-around of negative indices, the pair loop is about a
# third shorter. Kernel text is written as a[i, c]; `_flat_indexing` rewrites it.
FLAT_ARRAYS = ("x", "v", "w", "hist", "fpair", "tpj", "force", "torque", "sref")


def _flat_views(*names: str) -> str:
    return "    " + "; ".join(f"{a}f = {a}.reshape(-1)" for a in names)

_INDEX_2D = re.compile(r"\b(" + "|".join(FLAT_ARRAYS) + r")\[([ijk]), ([0-2])\]")


def _flat_indexing(line: str) -> str:
    return _INDEX_2D.sub(lambda m: f"{m.group(1)}f[{m.group(2)}3 + U{m.group(3)}]", line)


# The fused sweep keeps what a pair row gathers from its partner j in one record per particle,
# P[16 i : 16 i + 16] = x, radius, v, omega, force, torque: a far partner (index distances
# grow with N along any space-filling curve) then costs one 128-byte line pair instead of a
# line in each of six arrays. Records are 128-byte aligned; `pack`/`unpack` copy in and out.
RECORD = 16
RECORD_FIELDS = {"x": 0, "rad": 3, "v": 4, "w": 7, "force": 10, "torque": 13}
_REC_NAMES = {"x": "X", "rad": "RAD", "v": "V", "w": "W", "force": "F", "torque": "T"}
# list entries between the prefetch of a partner record and its use (measured at N = 262144:
# 0 -> 201 ns per particle-step, 8 -> 171, 16-48 -> 168-175, 64 -> 174)
PREFETCH_AHEAD = 32
# reverse-index entries between the prefetch of a stored pair force and its gather. With two
# threads the partner data of the particles near the other thread's half were last written by
# the other core; asking for them early overlaps those cross-core transfers (N = 4096, 2 threads:
# 86-90 ns per particle-step with both prefetches, 92-97 without; 1 thread the same)
GATHER_AHEAD = 16
_RECORD_VEC = re.compile(r"\b(x|v|w|force|torque)\[([ij]), ([0-2])\]")
_RECORD_RAD = re.compile(r"\brad\[([ij])\]")
_RECORD_BASE = re.compile(r"\b([ij]) = np\.uint64\(([^;]*)\); \1(3) = \1 \* U3")


def _record_indexing(line: str) -> str:
    """a[i, c] of the per-particle arrays -> their slot in the record array P."""
    line = _RECORD_BASE.sub(
        lambda m: f"{m.group(1)} = np.uint64({m.group(2)}); {m.group(1)}3 = {m.group(1)} * U3; "
        f"{m.group(1)}R = {m.group(1)} * U{RECORD}", line)
    line = _RECORD_VEC.sub(
        lambda m: f"P[{m.group(2)}R + U{RECORD_FIELDS[m.group(1)] + int(m.group(3))}]", line)
    return _RECORD_RAD.sub(lambda m: f"P[{m.group(1)}R + U{RECORD_FIELDS['rad']}]", line)


def _effects_digest() -> str:
    text = Path(fx.__file__).read_bytes() + Path(contact.__file__).read_bytes()
    return hashlib.sha256(text).hexdigest()[:16]


def _place_prefetch(lines: list[str], ahead: list[str]) -> list[str]:
    """Each `#PREFETCH` marker line replaced by the `ahead` lines at its indentation."""
    out: list[str] = []
    for line in lines:
        if line.strip() == "#PREFETCH":
            pad = line[: len(line) - len(line.lstrip())]
            out.extend(pad + a for a in ahead)
        else:
            out.append(line)
    return out


def _emit(lines: list[str], code: tuple[str, ...], indent: int) -> None:
    pad = " " * indent
    lines.extend(pad + c for c in code)


@dataclass(frozen=True)
class _Spec:
    """What the generated text depends on: the effect choice, the loop kind, the row layout,
    and what follows from the effects (state they need, scene parameters, hook code)."""

    chosen: dict
    parallel: bool
    split_rows: bool
    rotation: bool
    history: bool
    tangential: bool
    params: tuple
    funcs: tuple
    by_hook: dict
    unpack: tuple
    prange: str
    opts: str
    unit_opts: str
    pair_opts: str


def _spec(chosen: dict[str, str], parallel: bool, split_rows: bool) -> _Spec:
    effects = fx.resolve(chosen)
    need = fx.needs(effects)
    rotation = "rotation" in need
    history = "history" in need
    tangential = "tangential" in need
    params: list[str] = []
    for eff in effects:
        for p in eff.params:
            if p not in params:
                params.append(p)
    funcs = {f for eff in effects for f in eff.functions} | set(contact.PAIR_FUNCTIONS)
    if tangential:
        funcs |= set(contact.TANGENTIAL_FUNCTIONS)
    if rotation:
        funcs |= set(contact.ROTATION_FUNCTIONS)
    funcs = sorted(funcs)
    by_hook: dict[str, list[str]] = {}
    for eff in effects:
        by_hook.setdefault(eff.hook, []).extend(eff.code)
        if eff.spring_code:
            by_hook.setdefault("pair_spring", []).extend(eff.spring_code)
    unpack = [f"P_{p} = prm[{k}]" for k, p in enumerate(params)]
    prange = "nb.prange" if parallel else "range"
    # The pair kernel may fuse multiply-adds (FMA contraction only: no reassociation, no
    # finite-math assumptions; about 10 % faster). Its loops are not vectorised, so every pair
    # runs the same instructions for any thread count. The per-particle loops stay uncontracted:
    # there a vectorised body and its scalar remainder could fuse differently, and which
    # particles fall into the remainder depends on the thread count (measured: 1 and 2 threads
    # then differ in the last bits).
    return _Spec(
        chosen=dict(chosen), parallel=parallel, split_rows=split_rows, rotation=rotation,
        history=history, tangential=tangential, params=tuple(params), funcs=tuple(funcs),
        by_hook=by_hook, unpack=tuple(unpack), prange=prange,
        opts=f"parallel={parallel}, cache=True, error_model='numpy', nogil=True",
        unit_opts="cache=True, error_model='numpy', nogil=True, inline='always'",
        pair_opts="cache=True, error_model='numpy', nogil=True, fastmath={'contract'}")


def _header(g: _Spec) -> list[str]:
    chosen, split_rows, funcs = g.chosen, g.split_rows, g.funcs
    rotation, history = g.rotation, g.history
    L: list[str] = []
    L.append(f"# generated by packings.dem.kernels (API {KERNEL_API_VERSION}); do not edit")
    L.append("# effects: " + ", ".join(f"{s}={m}" for s, m in chosen.items()))
    L.append(f"# list rows: {'[apart | touching]' if split_rows else 'one sorted part'}")
    # Numba's cache tracks this file only; the effect functions it inlines live elsewhere, so
    # their source hash is part of this text (a changed effect gives a new kernel file)
    L.append(f"# effect functions: {_effects_digest()}")
    L.append("import math")
    L.append("import numba as nb")
    L.append("import numpy as np")
    L.append("from packings.dem.prefetch import prefetch")
    L.append("from packings.dem.contact import (")
    L.extend(f"    {f}," for f in funcs)
    L.append(")")
    L.append("")
    L.append(f"ROTATION = {rotation}")
    L.append(f"HISTORY = {history}")
    L.append("# unsigned indices: no negative-index wrap-around code in the hot loops")
    L.append("; ".join(f"U{c} = np.uint64({c})" for c in range(RECORD + 1)))
    L.append("# slots of the record fields")
    L.append("; ".join(f"REC_{_REC_NAMES[f]} = np.uint64({o})" for f, o in RECORD_FIELDS.items()))
    L.append(f"PREFETCH_AHEAD = {PREFETCH_AHEAD}")
    L.append(f"GATHER_AHEAD = {GATHER_AHEAD}")
    L.append("")
    return L


# ---- bodies shared by the separate passes and the fused sweep ----------------------------------
# One text per body, emitted twice: the separate passes (loops over all rows / particles) and the
# units the sweep calls (a row range / one particle) run identical arithmetic. With `scatter`
# (the fused sweep) the reverse sums of `scat` targets are scattered into their force slots by
# the rows.

def _pair_body(g: _Spec, scatter: bool) -> tuple[list[str], int]:
    """The body of the loop over one row's pairs, and where its contact test ends."""
    rotation, history, tangential = g.rotation, g.history, g.tangential
    by_hook = g.by_hook
    body: list[str] = []
    B = body.append
    B("k = np.uint64(k0); k3 = k * U3")
    B("j = np.uint64(nj[k]); j3 = j * U3")
    B("dx = xi0 - x[j, 0]")
    B("dy = xi1 - x[j, 1]")
    B("dz = xi2 - x[j, 2]")
    for c in "xyz":
        B(f"d{c} = minimal_image(d{c}, box, half_box)")
    B("r2 = dx * dx + dy * dy + dz * dz")
    B("rs = ri + rad[j]")
    # j's reverse sum is either scattered into force[j] here (scat[j]: j and all its reverse
    # partners belong to this thread, and force[j] was cleared) or gathered from the stored
    # pair force when j is finished
    # (the separate passes store every pair and gather: scatter=False emits no test)
    keep = ""
    if scatter:
        B("scatter = scat[j]")
        B("keep = store or not scatter")
        keep = "    "
    B("if r2 >= rs * rs:")
    if scatter:
        B("    if keep:")
    B(keep + "    fpair[k, 0] = 0.0; fpair[k, 1] = 0.0; fpair[k, 2] = 0.0")
    if rotation:
        B(keep + "    tpj[k, 0] = 0.0; tpj[k, 1] = 0.0; tpj[k, 2] = 0.0")
    if history:
        B("    hist[k, 0] = 0.0; hist[k, 1] = 0.0; hist[k, 2] = 0.0")
        B("    slide[k] = False")
    B("    continue")
    test_end = len(body)
    B("# from here on no data-dependent branches (selects instead): whether a contact slides")
    B("# or needs its spring turned is unpredictable from one pair to the next")
    B("r, nx, ny, nz = contact_normal(dx, dy, dz, r2)")
    B("delta = rs - r")
    B("vrx, vry, vrz = relative_velocity(vi0, vi1, vi2, v[j, 0], v[j, 1], v[j, 2], erate, "
      "dx, dy, dz)")
    if rotation:
        B("ai, aj = lever_arms(ri, rad[j], delta)")
        B("_ux, _uy, _uz = spin_velocity(ai, aj, wi0, wi1, wi2, w[j, 0], w[j, 1], w[j, 2], "
          "nx, ny, nz)")
        B("vrx -= _ux; vry -= _uy; vrz -= _uz")
    B("vn = normal_speed(vrx, vry, vrz, nx, ny, nz)")
    B("delta_dot = -vn")
    B("fn = 0.0")
    body.extend(by_hook.get("pair_normal", []))
    if tangential:
        B("vtx, vty, vtz = tangential_velocity(vrx, vry, vrz, vn, nx, ny, nz)")
        body.extend(by_hook.get("pair_spring", []))
        B("ftx = 0.0; fty = 0.0; ftz = 0.0")
        B("fdx = 0.0; fdy = 0.0; fdz = 0.0")
        body.extend(by_hook.get("pair_tangential", []))
        B("sliding = False")
        body.extend(by_hook.get("pair_limit", []))
        B("hist[k, 0] = nsx; hist[k, 1] = nsy; hist[k, 2] = nsz")
        B("slide[k] = sliding")
        B("gx = fn * nx + ftx; gy = fn * ny + fty; gz = fn * nz + ftz")
    else:
        B("gx = fn * nx; gy = fn * ny; gz = fn * nz")
    B("fx += gx; fy += gy; fz += gz")
    B("vs += fn * r")
    if rotation and tangential:
        B("_tx, _ty, _tz, ujx, ujy, ujz = contact_torques(nx, ny, nz, ftx, fty, ftz, ai, aj)")
        B("tx += _tx; ty += _ty; tz += _tz")
    if scatter:
        B("if scatter:")
        B("    force[j, 0] -= gx; force[j, 1] -= gy; force[j, 2] -= gz")
        if rotation and tangential:
            B("    torque[j, 0] += ujx; torque[j, 1] += ujy; torque[j, 2] += ujz")
        B("if keep:")
    B(keep + "fpair[k, 0] = gx; fpair[k, 1] = gy; fpair[k, 2] = gz")
    if rotation:
        if tangential:
            B(keep + "tpj[k, 0] = ujx; tpj[k, 1] = ujy; tpj[k, 2] = ujz")
        else:
            B(keep + "tpj[k, 0] = 0.0; tpj[k, 1] = 0.0; tpj[k, 2] = 0.0")
    return body, test_end


def _pair_row(g: _Spec, scatter: bool) -> list[str]:
    """One row of the half list: i's pairs, with the owner's sums."""
    rotation, split_rows = g.rotation, g.split_rows
    body, test_end = _pair_body(g, scatter)
    R: list[str] = []  # one row of the half list: i's pairs, with the owner's sums
    R.append("i = np.uint64(i0); i3 = i * U3")
    R.append("xi0 = x[i, 0]; xi1 = x[i, 1]; xi2 = x[i, 2]")
    R.append("vi0 = v[i, 0]; vi1 = v[i, 1]; vi2 = v[i, 2]")
    if rotation:
        R.append("wi0 = w[i, 0]; wi1 = w[i, 1]; wi2 = w[i, 2]")
        R.append("tx = 0.0; ty = 0.0; tz = 0.0")
    R.append("ri = rad[i]")
    R.append("fx = 0.0; fy = 0.0; fz = 0.0; vs = 0.0")
    # The row's first part holds the pairs apart when the list was built, the second the
    # contacts, each sorted by j: the contact test sees a run of misses then a run of hits,
    # and is predicted. While no pair of the first part touches, the contacts met are those
    # of the second part in increasing j, the canonical order. One that touches is met
    # before any contact is summed (the first part comes first): the row is then summed
    # in canonical order (canon) instead. Either way the same operations in the same order.
    # Plain rows (split_rows False) are one part in canonical order: just the loop.
    if split_rows:
        R.append("cs = csplit[i0]")
        R.append("fresh = False")
    R.append("for k0 in range(nstart[i0], nstart[i0 + 1]):")
    R.append("    #PREFETCH")
    _emit(R, tuple(body[:test_end]), 4)
    if split_rows:
        R.append("    if k0 < cs:  # a contact made since the list was built")
        R.append("        fresh = True")
        R.append("        break")
    _emit(R, tuple(body[test_end:]), 4)
    if split_rows:
        R.append("if fresh:")
        R.append("    for kk in range(nstart[i0], nstart[i0 + 1]):")
        R.append("        k0 = np.int64(canon[kk])")
        _emit(R, tuple(body), 8)
    # scattered: the reverse sum so far (complete: all reverse partners come earlier), plus
    # the own row; gathered later: the own row alone
    own = ""
    if scatter:
        R.append("if scat[i]:")
        R.append("    force[i, 0] += fx; force[i, 1] += fy; force[i, 2] += fz")
        if rotation:
            R.append("    torque[i, 0] += tx; torque[i, 1] += ty; torque[i, 2] += tz")
        R.append("else:")
        own = "    "
    R.append(own + "force[i, 0] = fx; force[i, 1] = fy; force[i, 2] = fz")
    if rotation:
        R.append(own + "torque[i, 0] = tx; torque[i, 1] = ty; torque[i, 2] = tz")
    if scatter:
        R.append("if store:  # the virial is read only after a stored step")
    R.append(own + "virp[i] = vs")
    return R


def _finish(g: _Spec, scatter: bool) -> list[str]:
    """One particle: reverse sums, body effects, second half kick."""
    rotation, by_hook = g.rotation, g.by_hook
    F: list[str] = []  # one particle: reverse sums, body effects, second half kick
    F.append("i = np.uint64(i0); i3 = i * U3")
    # the reverse sum, in owner order whether scattered or gathered (the same operations), then
    # the particle's own row sum
    gather: list[str] = ["fx = 0.0; fy = 0.0; fz = 0.0"]
    if rotation:
        gather.append("tx = 0.0; ty = 0.0; tz = 0.0")
    gather.append("q_last = rk.shape[0] - 1")
    gather.append("for q in range(rstart[i0], rstart[i0 + 1]):")
    gather.append("    qp = q + GATHER_AHEAD")
    gather.append("    qp = qp if qp < q_last else q_last")
    gather.append("    kp = np.uint64(rk[qp]) * U3")
    gather.append("    prefetch(fpairf, kp)" + ("; prefetch(tpjf, kp)" if rotation else ""))
    gather.append("    k = np.uint64(rk[np.uint64(q)]); k3 = k * U3")
    gather.append("    fx -= fpair[k, 0]; fy -= fpair[k, 1]; fz -= fpair[k, 2]")
    if rotation:
        gather.append("    tx += tpj[k, 0]; ty += tpj[k, 1]; tz += tpj[k, 2]")
    gather.append("fx += force[i, 0]; fy += force[i, 1]; fz += force[i, 2]")
    if rotation:
        gather.append("tx += torque[i, 0]; ty += torque[i, 1]; tz += torque[i, 2]")
    if scatter:
        F.append("if scat[i]:")
        F.append("    fx = force[i, 0]; fy = force[i, 1]; fz = force[i, 2]")
        if rotation:
            F.append("    tx = torque[i, 0]; ty = torque[i, 1]; tz = torque[i, 2]")
        F.append("else:")
        _emit(F, tuple(gather), 4)
    else:
        F.extend(gather)
    F.append("vx = v[i, 0]; vy = v[i, 1]; vz = v[i, 2]")
    _emit(F, tuple(by_hook.get("particle_force", [])), 0)
    F.append("force[i, 0] = fx; force[i, 1] = fy; force[i, 2] = fz")
    F.append("c = half_dt * inv_m[i]")
    F.append("v[i, 0] = vx + c * fx; v[i, 1] = vy + c * fy; v[i, 2] = vz + c * fz")
    if rotation:
        F.append("wx = w[i, 0]; wy = w[i, 1]; wz = w[i, 2]")
        F.append("radius = rad[i]")
        _emit(F, tuple(by_hook.get("particle_torque", [])), 0)
        F.append("torque[i, 0] = tx; torque[i, 1] = ty; torque[i, 2] = tz")
        F.append("c = half_dt * inv_i[i]")
        F.append("w[i, 0] = wx + c * tx; w[i, 1] = wy + c * ty; w[i, 2] = wz + c * tz")
    return F


def _separate_passes(g: _Spec, R: list[str], F: list[str], pair_views: str) -> list[str]:
    opts, prange, unpack = g.opts, g.prange, g.unpack
    L: list[str] = []
    L.append(f"@nb.njit({opts}, fastmath={{'contract'}})")
    L.append(
        "def pair_forces(x, v, w, rad, box, erate, dt, blocks, nstart, nj, csplit, canon, hist, "
        "slide, fpair, tpj, force, torque, virp, prm):"
    )
    L.append('    """Every listed pair once: its force on i is stored (for j\'s sum) and summed')
    L.append("    into i's force; i's torque and virial are summed too, j's torque is stored.")
    L.append('    Rows are split into blocks of equal pair counts, so threads share the work."""')
    _emit(L, tuple(unpack), 4)
    L.append("    half_box = 0.5 * box")
    L.append("    k_last = nj.shape[0] - 1")
    L.append(pair_views)
    L.append(f"    for b in {prange}(blocks.shape[0] - 1):")
    L.append("        for i0 in range(blocks[b], blocks[b + 1]):")
    _emit(L, tuple(R), 12)
    L.append("")
    L.append(f"@nb.njit({opts})")
    L.append(
        "def finish_forces(v, w, rad, inv_m, inv_i, rstart, rk, fpair, tpj, force, torque, "
        "prm, dt, pblocks):"
    )
    L.append('    """Add the pairs where i is the second particle (ordered by the owner), the body')
    L.append('    terms, and the second half kick; one particle block per thread."""')
    _emit(L, tuple(unpack), 4)
    L.append("    half_dt = 0.5 * dt")
    L.append(_flat_views("v", "w", "fpair", "tpj", "force", "torque"))
    L.append(f"    for b in {prange}(pblocks.shape[0] - 1):")
    L.append("        for i0 in range(pblocks[b], pblocks[b + 1]):")
    _emit(L, tuple(F), 12)
    L.append("")
    return L


def _sweep_units(g: _Spec, RP: list[str], FP: list[str]) -> list[str]:
    """The units of the fused sweep, on the record array P."""
    unpack, unit_opts, pair_opts = g.unpack, g.unit_opts, g.pair_opts
    L: list[str] = []
    L.append(f"@nb.njit({pair_opts})")
    L.append(
        "def pair_rows(lo, hi, P, box, erate, dt, nstart, nj, csplit, canon, hist, slide, fpair, "
        "tpj, virp, prm, scat, store):"
    )
    L.append('    """pair_forces for the rows lo..hi-1."""')
    _emit(L, tuple(unpack), 4)
    L.append("    half_box = 0.5 * box")
    L.append(_flat_views("hist", "fpair", "tpj"))
    L.append("    k_last = nj.shape[0] - 1")
    L.append("    for i0 in range(lo, hi):")
    _emit(L, tuple(RP), 8)
    L.append("")
    L.append(f"@nb.njit({unit_opts})")
    L.append(
        "def finish_one(i0, P, inv_m, inv_i, rstart, rk, fpairf, tpjf, prm, half_dt, scat):"
    )
    L.append('    """finish_forces for particle i0."""')
    _emit(L, tuple(unpack), 4)
    _emit(L, tuple(FP), 4)
    L.append("")
    return L


def _schedule(g: _Spec) -> list[str]:
    """The fixed schedule (schedule.py.tmpl): the sweep, many steps in compiled code, the
    pressure."""
    text = resources.files("packings.dem").joinpath("schedule.py.tmpl").read_text()
    lines = text.splitlines()
    while lines and lines[0].startswith("#"):
        lines.pop(0)
    return "\n".join(lines).format(opts=g.opts, unit_opts=g.unit_opts, prange=g.prange,
                                   record=RECORD).split("\n")


def generate_source(chosen: dict[str, str], parallel: bool = True,
                    split_rows: bool = True) -> tuple[str, tuple[str, ...]]:
    """Python source of the kernels for the effect choice `chosen` (slot -> model).

    split_rows: the row loop expects [apart | touching] rows (`nbr.partition_rows`) and leaves
    a row with a contact made since the build for the canonical path; False emits the plain
    loop over rows sorted by partner. The arguments are the same either way."""
    g = _spec(chosen, parallel, split_rows)
    rotation, history, split_rows = g.rotation, g.history, g.split_rows
    R, F = _pair_row(g, False), _finish(g, False)
    RS, FS = _pair_row(g, True), _finish(g, True)
    RP = [_flat_indexing(_record_indexing(line)) for line in RS]
    # ask for the record of the partner PREFETCH_AHEAD entries on (rows are consecutive in k)
    ahead = [
        "kp = k0 + PREFETCH_AHEAD",
        "kp = kp if kp < k_last else k_last",
        f"jp = np.uint64(nj[kp]) * U{RECORD}",
        "prefetch(P, jp); prefetch(P, jp + U8)",
    ]
    if history:  # the spring stream too: hardware prefetch stops at page ends (-3 %)
        ahead.append("prefetch(histf, np.uint64(kp) * U3)")
    RP = _place_prefetch(RP, ahead)
    FP = [_flat_indexing(_record_indexing(line)) for line in FS]
    R = [_flat_indexing(line) for line in R]
    # the separate pair pass asks for the partner's position, velocity (and spin) as far ahead
    R = _place_prefetch(R, [
        "kp = k0 + PREFETCH_AHEAD",
        "kp = kp if kp < k_last else k_last",
        "jp = np.uint64(nj[kp]) * U3",
        "prefetch(xf, jp); prefetch(vf, jp)" + ("; prefetch(wf, jp)" if rotation else ""),
    ])
    F = [_flat_indexing(line) for line in F]
    pair_views = _flat_views("x", "v", "w", "hist", "fpair", "tpj", "force", "torque")
    L = _header(g)
    L += _separate_passes(g, R, F, pair_views)
    L += _sweep_units(g, RP, FP)
    L += _schedule(g)
    source = "\n".join(L) + "\n"
    if not split_rows:  # the plain loop reads neither csplit nor canon: no such arguments
        source = source.replace("nj, csplit, canon,", "nj,")
        assert "csplit," not in source and "canon," not in source
    return source, g.params




_LOADED: dict[str, KernelSet] = {}


def compile_kernels(chosen: dict[str, str], parallel: bool = True,
                    split_rows: bool = True) -> KernelSet:
    """Generate (or reuse) and import the kernel module for `chosen` (and the row layout)."""
    ordered = {slot: chosen[slot] for slot in fx.SLOTS if slot in chosen}
    source, params = generate_source(ordered, parallel=parallel, split_rows=split_rows)
    digest = hashlib.sha256(source.encode()).hexdigest()[:16]
    if digest in _LOADED:
        return _LOADED[digest]
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"kernel_{digest}.py"
    if not path.exists() or path.read_text() != source:
        tmp = path.with_suffix(f".tmp{os.getpid()}")
        tmp.write_text(source)
        os.replace(tmp, path)
    name = f"packings_kernel_{digest}"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    need = fx.needs(fx.resolve(ordered))
    kset = KernelSet(
        chosen=tuple(ordered.items()),
        param_names=params,
        rotation="rotation" in need,
        history="history" in need,
        module=module,
        source_path=path,
        split_rows=split_rows,
    )
    _LOADED[digest] = kset
    return kset


def describe(chosen: dict[str, str]) -> str:
    """Human-readable active effect set, e.g. for the start of a run."""
    active = [f"{slot}={model}" for slot, model in chosen.items() if model != "none"]
    return ", ".join(active)


__all__ = ["KernelSet", "compile_kernels", "generate_source", "describe", "cache_dir",
           "Particles", "NeighbourRows", "WorkPlan"]
