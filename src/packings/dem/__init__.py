"""Numba DEM engine: frictional polydisperse spheres in a periodic box under isotropic strain
control. Kernels are generated for exactly the effects a scene calls for."""

from packings.dem.runtime import configure_threading_layer

# before any compiled parallel call of the process (see packings.dem.runtime)
configure_threading_layer()

from packings.dem.engine import MemorySink, NumericalError, Simulation, State, run_protocol  # noqa: E402
from packings.dem.scene import Scene, load_scene  # noqa: E402

__all__ = ["MemorySink", "NumericalError", "Scene", "Simulation", "State", "load_scene",
           "run_protocol"]
