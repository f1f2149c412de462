"""The DEM driver: state, time stepping under isotropic strain control, protocol and outputs.

Kinematics. The box length follows L = L0 exp(-strain) with d(strain)/dt = strain_rate (the
true strain rate, the same in x, y and z). Positions are remapped affinely every step and the
stored velocities are the non-affine (peculiar) ones, so E_k = sum m v^2 / 2 is the non-affine
kinetic energy computed directly. Contact kinematics include the affine relative velocity
-strain_rate (x_i - x_j). Integration is velocity Verlet (second order for the elastic forces;
the velocity-dependent forces use the half-step velocity, first order).

The physics lives in the generated kernels; this module schedules them and never does I/O: it
hands series rows and frames to a sink (see `packings.io`).

The engine is split by concern: `state` (State, sinks), `observables` (contact statistics and
tables), `plan` (work plan and size rules), `simulation` (Simulation), `protocol` (stages,
progress, run_protocol), `runtime` (threads, layer, call length). This module gathers their
public names.
"""

from packings.dem.observables import (
    MAX_RELATIVE_OVERLAP,
    SERIES_COLUMNS,
    contact_stats,
    contact_table,
    load_springs,
)
from packings.dem.plan import (
    LATE_FINISH_WEIGHT,
    PAIR_BLOCKS,
    SPLIT_ROWS_MIN_PARTICLES,
    SWEEP_BLOCK,
    SWEEP_MIN_PARTICLES,
    SWEEP_MIN_PARTICLES_ONE_THREAD,
    balanced_blocks,
    particle_blocks,
    sweep_plan,
    use_split_rows,
    use_sweep,
)
from packings.dem.protocol import Interrupted, Progress, check_protocol, run_protocol
from packings.dem.simulation import Simulation
from packings.dem.state import MemorySink, NumericalError, Sink, State

__all__ = [
    "LATE_FINISH_WEIGHT", "MAX_RELATIVE_OVERLAP", "PAIR_BLOCKS", "SERIES_COLUMNS",
    "SPLIT_ROWS_MIN_PARTICLES", "SWEEP_BLOCK", "SWEEP_MIN_PARTICLES",
    "SWEEP_MIN_PARTICLES_ONE_THREAD", "Interrupted", "MemorySink", "NumericalError", "Progress",
    "Simulation", "Sink", "State", "balanced_blocks", "check_protocol", "contact_stats",
    "contact_table", "load_springs", "particle_blocks", "run_protocol", "sweep_plan",
    "use_split_rows", "use_sweep",
]
