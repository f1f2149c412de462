"""The W2 solvers' tuning constants, in one frozen record, and the record of how a value was
obtained. Every constant is a speed choice: the value returned is exact (within `rtol`)
whatever they are. Their measured reasons are in docs/topology.md."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Tuning:
    # --- which solver ---------------------------------------------------------------------
    small: int = 0  # POT's dense network simplex up to this many points in both diagrams
    race_nodes: int = 4000  # from this many points on, the auction's locality check decides
    # --- the candidate graph ----------------------------------------------------------------
    k: int = 32  # nearest neighbours per point, both ways
    k_small: int = 16  # ... in pairs of fewer than race_nodes points (SSP first, no check)
    k_ssp: int = 8  # ... of which SSP's first attempt there takes the nearest k_ssp
    line_ranks: int = 4  # never-dying points joined to those within 4 ranks of their quantile
    # (-1: no such arcs)
    per_row: int = 16  # violating arcs a certificate adds per row and round
    # --- exactness ---------------------------------------------------------------------------
    rtol: float = 1e-11  # accepted proven gap on W2^2, relative
    max_rounds: int = 60  # certificate rounds (column generation) before giving up
    # --- successive shortest paths (local matchings) ------------------------------------------
    ssp_budget: float = 40.0  # SSP work budget of a local matching, touched nodes per node
    # --- forward-reverse auction (non-local matchings) ----------------------------------------
    auction_eps0: float = 0.25  # first eps, times the largest arc cost
    auction_theta: float = 8.0  # eps falls by this factor per phase
    auction_bids: int = 400  # bid budget of one auction call, per node
    decide: float = 1e-6  # eps (x the largest cost) at which the first auction checks locality
    widen: int = 4  # factor on k once the locality check shows a non-local matching
    nonlocal_share: float = 0.1  # share of violating rows that marks a matching as non-local
    widen_rounds: int = 3  # rounds in which a non-local matching widens the graph
    cg_every: float = 64.0  # a warm auction certifies each time eps falls by this factor
    cg_from: float = 1e-4  # ... once eps is below this x the largest cost
    graph_pad: int = 16  # free slots per row and column of the auction's graph for new arcs


TUNING = Tuning()


@dataclass
class W2Info:
    """How a W2 value was obtained (returned with ``return_info=True``)."""

    method: str  # 'trivial', 'pot', 'sparse', 'pot-fallback', 'failed'
    value: float
    lower_bound: float  # proven lower bound on W2 (== value when exact)
    rounds: int = 0
    n_candidates: int = 0
    checks: int = 0  # certificates part-way through warm auctions
    n_augmentations: int = 0  # SSP augmentations plus auction bids
    gap_bound: float = 0.0  # proven bound on (cost - optimal cost), cost = W2^2
    notes: list = field(default_factory=list)

    @classmethod
    def empty(cls) -> W2Info:
        return cls(method="sparse", value=float("nan"), lower_bound=0.0)

    def merge(self, part: W2Info) -> None:
        """Add the work of `part` (one solver's attempt); its value if it gave one."""
        self.rounds += part.rounds
        self.n_augmentations += part.n_augmentations
        self.n_candidates = part.n_candidates or self.n_candidates
        self.checks += part.checks
        self.notes.extend(part.notes)
        if part.value == part.value:  # not NaN: the part gave the value
            self.value, self.gap_bound, self.lower_bound = (part.value, part.gap_bound,
                                                            part.lower_bound)
