"""What the assistance can see of the world: occupancy grids, clearance, pruning."""

from mpteleop.world.grid import MAX_CELLS, UNKNOWN, OccupancyGrid, grid_from_array
from mpteleop.world.maps import MapFileError, load_map, save_map
from mpteleop.world.raycast import cast_rays, scan_angles
from mpteleop.world.scan import grid_from_points, scan_points, scan_rays

__all__ = [
    "MAX_CELLS",
    "UNKNOWN",
    "MapFileError",
    "OccupancyGrid",
    "cast_rays",
    "grid_from_array",
    "grid_from_points",
    "load_map",
    "save_map",
    "scan_angles",
    "scan_points",
    "scan_rays",
]
