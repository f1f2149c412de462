"""Numba DEM engine: frictional polydisperse spheres in a periodic box under isotropic strain
control. Kernels are generated for exactly the effects a scene calls for."""

from packings.dem.engine import MemorySink, NumericalError, Simulation, State, run_protocol
from packings.dem.scene import Scene, load_scene

__all__ = ["MemorySink", "NumericalError", "Scene", "Simulation", "State", "load_scene",
           "run_protocol"]
