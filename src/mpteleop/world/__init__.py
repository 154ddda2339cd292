"""What the assistance can see of the world: occupancy grids, clearance, pruning."""

from mpteleop.world.grid import MAX_CELLS, UNKNOWN, OccupancyGrid, grid_from_array
from mpteleop.world.maps import MapFileError, load_map, save_map

__all__ = [
    "MAX_CELLS",
    "UNKNOWN",
    "MapFileError",
    "OccupancyGrid",
    "grid_from_array",
    "load_map",
    "save_map",
]
