"""Force-network topology: persistence diagrams (beta0, beta1) of normal and tangential
force networks, their measures, and distances between diagrams (W2, bottleneck).

See docs/topology.md for the conventions."""

from .analysis import FrameTopology, frame_distances
from .diagrams import diagrams
from .distances import W2Info, bottleneck, wasserstein
from .measures import Measures, measures
from .networks import Network, force_networks
from .storage import distances_table, measures_table, read_diagrams, write_diagrams

__all__ = [
    "diagrams",
    "wasserstein",
    "bottleneck",
    "W2Info",
    "measures",
    "Measures",
    "force_networks",
    "Network",
    "FrameTopology",
    "frame_distances",
    "write_diagrams",
    "read_diagrams",
    "measures_table",
    "distances_table",
]
