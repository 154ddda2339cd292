"""What the assistance can see of the world: occupancy grids, clearance, pruning."""

from mpteleop.world.grid import MAX_CELLS, UNKNOWN, OccupancyGrid, grid_from_array

__all__ = ["MAX_CELLS", "UNKNOWN", "OccupancyGrid", "grid_from_array"]
