"""packings: DEM compression of frictional sphere packings and persistence analysis of their
force networks, reproducing Taghizadeh, Luding, Basak & Kondic, Soft Matter 2024, 20, 6440."""

__version__ = "0.1.0"
