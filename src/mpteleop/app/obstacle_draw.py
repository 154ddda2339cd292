"""Drawing an :class:`~mpteleop.app.snapshot.ObstacleLayer`: map cells filled, true shapes outlined.

The blocked cells are rendered once, one pixel a cell, to a colour-keyed surface; a frame
cuts out the cells in view and scales them to the screen (nearest neighbour: the cells
stay crisp). The true shapes in view are outlined over them.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.app.snapshot import ObstacleLayer

__all__ = ["BLOCKED", "SHAPE", "ObstacleDrawer"]

#: Colour of the map's blocked cells (what the assistance sees).
BLOCKED = (118, 88, 62)
#: Colour of the true shapes' outlines (what the vehicle hits).
SHAPE = (222, 184, 135)
_KEY = (255, 0, 255)  # the transparent colour of the cell surface


class ObstacleDrawer:
    """Draws one layer onto views of a :class:`~mpteleop.app.render.Renderer`.

    Parameters
    ----------
    pg : module
        pygame.
    layer : ObstacleLayer
    """

    def __init__(self, pg, layer: ObstacleLayer) -> None:
        self.pg = pg
        self.layer = layer
        rgb = np.empty((*layer.blocked.shape, 3), dtype=np.uint8)
        rgb[...] = _KEY
        rgb[layer.blocked] = BLOCKED
        # surfarray is indexed [x, y], screen y down: columns first, the top row last
        self.cells = pg.surfarray.make_surface(np.ascontiguousarray(rgb[::-1].transpose(1, 0, 2)))
        self.cells.set_colorkey(_KEY)

    def draw(self, surface, origin: np.ndarray, scale: float, view: tuple[int, int]) -> None:
        """Draw the layer for a view: world (0, 0) at screen ``origin`` px, ``scale`` px/m.

        ``view`` (width, height) px is the part of the surface that shows the map.
        """
        pg = self.pg
        lay = self.layer
        h, w = lay.blocked.shape
        res = lay.resolution
        ox, oy = lay.origin
        vw, vh = view
        x_lo, x_hi = -origin[0] / scale, (vw - origin[0]) / scale
        y_lo, y_hi = (origin[1] - vh) / scale, origin[1] / scale
        c0 = min(max(math.floor((x_lo - ox) / res), 0), w)
        c1 = min(max(math.ceil((x_hi - ox) / res), 0), w)
        r0 = min(max(math.floor((y_lo - oy) / res), 0), h)
        r1 = min(max(math.ceil((y_hi - oy) / res), 0), h)
        if c1 > c0 and r1 > r0:
            left = round(origin[0] + scale * (ox + c0 * res))
            right = round(origin[0] + scale * (ox + c1 * res))
            top = round(origin[1] - scale * (oy + r1 * res))
            bottom = round(origin[1] - scale * (oy + r0 * res))
            if right > left and bottom > top:
                sub = self.cells.subsurface((c0, h - r1, c1 - c0, r1 - r0))
                surface.blit(pg.transform.scale(sub, (right - left, bottom - top)), (left, top))
        self._outlines(surface, origin, scale, (x_lo, x_hi, y_lo, y_hi))

    def _outlines(self, surface, origin: np.ndarray, scale: float, box) -> None:
        pg = self.pg
        x_lo, x_hi, y_lo, y_hi = box
        d = self.layer.discs
        near = (
            (d[:, 0] + d[:, 2] > x_lo)
            & (d[:, 0] - d[:, 2] < x_hi)
            & (d[:, 1] + d[:, 2] > y_lo)
            & (d[:, 1] - d[:, 2] < y_hi)
        )
        width = 2 if scale >= 60 else 1
        for x, y, r in d[near]:
            centre = (origin[0] + scale * x, origin[1] - scale * y)
            pg.draw.circle(surface, SHAPE, centre, max(scale * r, 1.0), width)
        b = self.layer.boxes
        near = (b[:, 2] > x_lo) & (b[:, 0] < x_hi) & (b[:, 3] > y_lo) & (b[:, 1] < y_hi)
        for x0, y0, x1, y1 in b[near]:
            # clipped to the view (plus a margin) so that a long wall stays a small rectangle
            x0, x1 = max(x0, x_lo - 1.0), min(x1, x_hi + 1.0)
            y0, y1 = max(y0, y_lo - 1.0), min(y1, y_hi + 1.0)
            left, top = origin[0] + scale * x0, origin[1] - scale * y1
            rect = pg.Rect(
                round(left), round(top), round(scale * (x1 - x0)), round(scale * (y1 - y0))
            )
            pg.draw.rect(surface, SHAPE, rect, width)

    def minimap(self, surface, corner: tuple[float, float], scale: float, height: int) -> None:
        """Draw the blocked cells into a minimap: world ``corner`` (x0, y0) m at its bottom left."""
        lay = self.layer
        h, w = lay.blocked.shape
        size = (
            max(round(w * lay.resolution * scale), 1),
            max(round(h * lay.resolution * scale), 1),
        )
        left = (lay.origin[0] - corner[0]) * scale
        top = height - (lay.origin[1] + h * lay.resolution - corner[1]) * scale
        surface.blit(self.pg.transform.scale(self.cells, size), (round(left), round(top)))
