"""Which solver gives W2 for which pair of diagrams, and why: `solve`, read top to bottom.

All paths are exact: the sparse solvers stop only when a dual certificate over the complete
graph proves the gap on W2^2 below ``rtol`` (docs/topology.md). What differs is the speed:
SSP is fastest where nearly every point keeps its nearest partner (consecutive frames), the
auction where a change of force scale moves every partner far (events); POT (dense) only
where asked for or where round-off keeps every certificate from closing.
"""

from __future__ import annotations

import math
import threading
from dataclasses import replace

import numpy as np

from .auction import AuctionRun, solve_auction
from .candidates import Candidates, build_tree
from .points import diagonal_cost, w2_pot
from .ssp import solve_ssp
from .tuning import TUNING, Tuning, W2Info


def solve(a: np.ndarray, b: np.ndarray, method: str = "auto",
          t: Tuning = TUNING) -> tuple[float, W2Info]:
    """W2 of two canonically ordered diagrams (`points.order_pair`) and how it was obtained."""
    n, m = a.shape[0], b.shape[0]
    if method not in ("auto", "sparse", "pot"):
        raise ValueError(f"unknown method {method!r} (allowed: auto, sparse, pot)")
    # 1. Nothing to match on one side: every point goes to the diagonal.
    if n == 0 or m == 0:
        val = math.sqrt(math.fsum(diagonal_cost(b if n == 0 else a).tolist()))
        return val, W2Info("trivial", val, val)
    # 2. The same diagram (a frame without change): 0.
    if n == m and np.array_equal(a, b):
        return 0.0, W2Info("trivial", 0.0, 0.0)
    # 3. POT's dense network simplex where asked for (also for pairs of at most t.small
    #    points; default none: the sparse solvers are as fast on the small window pairs).
    if method == "pot" or (method == "auto" and n + m <= t.small):
        val = w2_pot(a, b)
        return val, W2Info("pot", val, val)
    # 4. The sparse exact solvers: SSP for local matchings, the auction for the others,
    #    exact SSP without a budget where the auction's certificate cannot close. Below
    #    race_nodes points fewer neighbours suffice: the certificate adds the few missing
    #    arcs, and building and searching the graph costs less (docs/topology.md).
    if n + m < t.race_nodes:
        t = replace(t, k=t.k_small)
    val, info = solve_sparse(a, b, t)
    # 5. Round-off kept every certificate from closing: POT, the reference.
    if val is None:
        val = w2_pot(a, b)
        info.method = "pot-fallback"
        info.value = info.lower_bound = val
    return val, info


def solve_sparse(a, b, t: Tuning = TUNING, init: str = "auction"
                 ) -> tuple[float | None, W2Info]:
    """Sparse exact W2 with a dual certificate (column generation) on the candidate graph:
    the k nearest neighbours both ways plus the never-dying points' quantile arcs.
    Returns (value, info), or (None, info) with method 'failed' when no certificate closes
    (round-off only).

    ``init="auction"``: SSP under the work budget of a local matching, or the auction
    (`local_or_not`); exact SSP without a budget only if the auction's certificate does
    not close (price wars of tied points).  ``init="column"``: exact SSP from column
    reduction only (the reference of the tests)."""
    trees = (build_tree(a), build_tree(b))
    graph = Candidates(a, b, t.k, t.line_ranks, trees)
    info = W2Info.empty()
    if init == "auction":
        val, exceeded = local_or_not(a, b, graph, info, t, trees)
        if val is not None or not exceeded:
            if val is None:
                info.method = "failed"
            return val, info
        info.notes.append("auction: certificate not closed, exact SSP")
    val, _ = solve_ssp(a, b, *graph.arcs(), info, t, False, trees[1])
    if val is None:
        info.method = "failed"
    return val, info


def racing(nodes: int, t: Tuning = TUNING) -> bool:
    """Whether SSP and the auction run side by side (two or more Numba threads)."""
    import numba

    return numba.get_num_threads() >= 2 and nodes >= t.race_nodes


def local_or_not(a, b, graph: Candidates, info: W2Info, t: Tuning, trees):
    """SSP under the work budget of a local matching, or the auction.  Returns (value or
    None, whether SSP's budget ran out or SSP was not used).

    Below ``race_nodes`` points: SSP on the ``k_ssp`` nearest of the candidate lists, and
    where its budget runs out, the auction on all of them.  From
    ``race_nodes`` on the auction's locality check decides (part-way through its first
    solve, `auction.AuctionRun`): not local, the auction alone; local, SSP under its
    budget, then the auction if that runs out (or SSP alone if the auction finished before
    its check).  With two or more Numba threads the two run side by side from the start
    and the loser is stopped (`_race`): the same value and record as with one thread
    (`_in_turn`), without the wait for a failing SSP attempt or for the check."""
    n, m = a.shape[0], b.shape[0]
    if n + m < t.race_nodes:
        val, exceeded = solve_ssp(a, b, *graph.arcs(t.k_ssp), info, t, True, trees[1])
        if val is None and exceeded:
            val = solve_auction(a, b, *graph.arcs(), info, t, trees)
        return val, exceeded
    rows, cols = graph.arcs()

    def ssp(part, stop=None):
        return solve_ssp(a, b, rows, cols, part, t, True, trees[1], stop)

    if not (t.widen > 1 and t.k < max(n, m)):
        val, exceeded = ssp(info)
        if val is None and exceeded:
            val = solve_auction(a, b, rows, cols, info, t, trees)
        return val, exceeded
    ssp_part, auction_part = W2Info.empty(), W2Info.empty()
    run = AuctionRun(a, b, rows, cols, auction_part, t, trees)
    far, (sval, exceeded), aval = (_race if racing(n + m, t) else _in_turn)(
        lambda stop=None: ssp(ssp_part, stop), run)
    if far:
        info.merge(auction_part)
        return aval, True
    info.merge(ssp_part)
    if not (sval is None and exceeded):
        return sval, exceeded
    info.merge(auction_part)
    return aval, exceeded


def _in_turn(ssp, run: AuctionRun):
    """One thread: the auction to its locality check, then SSP if local (see
    `local_or_not`), and the rest of the auction only if needed.  Returns (not local,
    (SSP value, its budget ran out), auction value)."""
    far = run.to_check()
    if far:
        return True, (None, True), run.finish()
    sres = ssp()
    if far is None or (sres[0] is None and sres[1]):  # it finished first, or SSP gave up
        return False, sres, run.finish()
    return False, sres, None


def _race(ssp, run: AuctionRun):
    """Two threads: the auction on a second thread beside SSP (see `local_or_not`); SSP is
    stopped when the auction's check finds the matching not local, the auction when SSP
    settled a local one.  Returns as `_in_turn`."""
    import numba

    stop_ssp = np.zeros(1, np.int8)
    decided = threading.Event()
    result = {"far": False}  # what the auction's thread leaves behind
    threads = numba.get_num_threads()

    def run_auction():
        try:
            numba.set_num_threads(threads)  # the caller's share (the setting is per thread)
            result["far"] = bool(run.to_check())
            if result["far"]:
                stop_ssp[0] = 1
            decided.set()
            result["value"] = run.finish()
        except BaseException as exc:  # re-raised in the calling thread
            result["error"] = exc
        finally:
            decided.set()

    worker = threading.Thread(target=run_auction, name="w2-auction", daemon=True)
    worker.start()
    try:
        sres = ssp(stop_ssp)
        decided.wait()
    except BaseException:
        run.stop[0] = 1
        worker.join()
        raise
    if not result["far"] and not (sres[0] is None and sres[1]):
        run.stop[0] = 1  # SSP settled a local matching
    worker.join()
    if "error" in result:
        raise result["error"]
    if result["far"]:
        sres = (None, True)
    return result["far"], sres, result.get("value")
