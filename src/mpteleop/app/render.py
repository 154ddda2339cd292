"""Drawing a :class:`~mpteleop.app.snapshot.Snapshot`: a pure function of the snapshot.

Top-down view of the track and the vehicle (the paper's Fig. 1 and Fig. 6): the whole
library fan in grey, the available set coloured by belief (viridis: dark = low, yellow =
high; uniform teal without an intent model), the executing primitive highlighted in red,
the recent trail; for the quadrotor an altitude strip on the right; a heads-up display.
Among obstacles (:mod:`mpteleop.app.obstacle_draw`): the map's blocked cells filled and
the true shapes outlined, the task path thin with its goal circled, the pruned primitives
of the fan dimmed, the footprint disc (red while it overlaps a shape) and the clearance,
safe set, contacts and stop reason in the HUD.
pygame-ce is imported when a :class:`Renderer` is made.
"""

from __future__ import annotations

import math

import numpy as np

from mpteleop.app.obstacle_draw import ObstacleDrawer
from mpteleop.app.snapshot import Scene, Snapshot, fmt
from mpteleop.devices._sdl import require_pygame

__all__ = ["Renderer", "belief_colors"]

BACKGROUND = (24, 26, 30)
TRACK = (90, 96, 110)
FAN = (70, 72, 78)
SELECTED = (235, 64, 52)
TRAIL = (120, 170, 255)
VEHICLE = (250, 250, 250)
TEXT = (225, 228, 235)
WARN = (255, 170, 40)
UNIFORM = (40, 170, 160)
PRUNED = (44, 46, 52)
SAFE = (118, 124, 138)
FOOTPRINT = (200, 205, 215)
CONTACT = (255, 40, 40)
STRIP_W = 70

# viridis anchors (0, 0.25, 0.5, 0.75, 1)
_VIRIDIS = np.array(
    [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]], dtype=float
)


def belief_colors(weights: np.ndarray) -> np.ndarray:
    """RGB (K, 3) uint8 of belief ``weights`` (K,) scaled by their maximum (viridis)."""
    w = np.asarray(weights, dtype=float)
    top = float(w.max()) if w.size else 0.0
    x = np.clip(w / top, 0.0, 1.0) if top > 0 else np.zeros_like(w)
    pos = x * (len(_VIRIDIS) - 1)
    i = np.minimum(pos.astype(int), len(_VIRIDIS) - 2)
    f = (pos - i)[:, None]
    return ((1 - f) * _VIRIDIS[i] + f * _VIRIDIS[i + 1]).astype(np.uint8)


def _ribbons(px: np.ndarray, half_width: float, chunk: int = 40) -> list[list]:
    """Polygons of a wide polyline ``px`` (N, 2): its left and right offsets joined.

    In chunks of ``chunk`` vertices, so that a polygon cannot overlap itself.
    """
    if len(px) < 2:
        return []
    d = np.gradient(px, axis=0)
    n = np.column_stack([-d[:, 1], d[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-9)
    left, right = px + half_width * n, px - half_width * n
    out = []
    for a in range(0, len(px) - 1, chunk):
        b = min(a + chunk + 1, len(px))
        out.append(np.vstack([left[a:b], right[a:b][::-1]]).tolist())
    return out


class Renderer:
    """Draws snapshots of one scene onto a pygame surface.

    Parameters
    ----------
    scene : Scene
    size : (int, int), default=(1280, 720)
        Surface size, px.
    follow : bool, default=True
        Follow the vehicle (False: the whole scene).
    pixels_per_m : float, default=300.0
        Scale when following.
    blind : bool, default=False
        The experiment's blinded view: no frame rate (it depends on the drawing load) and
        only the HUD lines of :data:`mpteleop.app.blind.BLIND_HUD_KEYS`.
    """

    def __init__(
        self,
        scene: Scene,
        size: tuple[int, int] = (1280, 720),
        *,
        follow: bool = True,
        pixels_per_m: float = 300.0,
        blind: bool = False,
    ) -> None:
        self.blind = bool(blind)
        self.pg = pg = require_pygame()
        if not pg.font.get_init():
            pg.font.init()
        self.scene = scene
        self.size = (int(size[0]), int(size[1]))
        self.follow = bool(follow)
        self.font = pg.font.Font(None, 22)
        self.big = pg.font.Font(None, 40)
        strip = STRIP_W if scene.altitude else 0
        self.map_w = self.size[0] - strip
        x0, x1, y0, y1 = scene.bounds
        self.fit_scale = min(self.map_w / (x1 - x0), self.size[1] / (y1 - y0))
        self.scale = max(float(pixels_per_m), self.fit_scale) if follow else self.fit_scale
        self._set_view(np.array([0.5 * (x0 + x1), 0.5 * (y0 + y1)]))
        self._minimap = None
        self._mini = (0.0, 0.0, 1.0, 1)
        self._obstacles = ObstacleDrawer(pg, scene.obstacles) if scene.obstacles else None

    def _set_view(self, center: np.ndarray) -> None:
        c = np.asarray(center, dtype=float)[:2]
        self.origin = np.array(
            [0.5 * self.map_w - self.scale * c[0], 0.5 * self.size[1] + self.scale * c[1]]
        )

    def to_screen(self, xy: np.ndarray) -> np.ndarray:
        """World xy (..., 2) m → screen px (..., 2) of the current view (y up on screen)."""
        xy = np.asarray(xy, dtype=float)
        out = np.empty(xy.shape)
        out[..., 0] = self.origin[0] + self.scale * xy[..., 0]
        out[..., 1] = self.origin[1] - self.scale * xy[..., 1]
        return out

    def _track_px(self) -> np.ndarray:
        """The track in screen px of the current view, (N, 2).

        Closed tracks closed, thinned to vertices about a quarter of the track width apart.
        """
        path = self._track_thinned()
        return self.to_screen(path)

    def _track_thinned(self) -> np.ndarray:
        if getattr(self, "_thin", None) is None:
            path = self.scene.path[:, :2]
            seg = np.linalg.norm(np.diff(path, axis=0), axis=1)
            spacing = float(np.median(seg)) if seg.size else 1.0
            width_m = max(3, int(0.08 * self.scale)) / self.scale
            step = max(1, int(0.25 * width_m / max(spacing, 1e-9)))
            thin = path[::step]
            if len(path) and not np.array_equal(thin[-1], path[-1]):
                thin = np.vstack([thin, path[-1:]])
            if self.scene.closed:
                thin = np.vstack([thin, thin[:1]])
            self._thin = thin
        return self._thin

    def _visible_runs(self, px: np.ndarray, margin: float) -> list[list]:
        """Consecutive stretches of the polyline ``px`` (N, 2) that touch the view.

        Drawing only these keeps each drawing call short (pygame holds Python's
        interpreter lock while it draws, and the control thread must not wait long).
        """
        w, h = self.map_w, self.size[1]
        inside = (
            (px[:, 0] > -margin)
            & (px[:, 0] < w + margin)
            & (px[:, 1] > -margin)
            & (px[:, 1] < h + margin)
        )
        # keep a segment if either end is inside
        keep = inside.copy()
        keep[1:] |= inside[:-1]
        keep[:-1] |= inside[1:]
        runs: list[list] = []
        idx = np.flatnonzero(keep)
        if idx.size == 0:
            return runs
        breaks = np.flatnonzero(np.diff(idx) > 1)
        for a, b in zip(np.r_[0, breaks + 1], np.r_[breaks, idx.size - 1], strict=True):
            if b > a:
                runs.append(px[idx[a] : idx[b] + 1].tolist())
        return runs

    def _draw_minimap(self):
        """The whole track, small, for the corner: (surface, (x0, y0, scale, height))."""
        pg = self.pg
        x0, x1, y0, y1 = self.scene.bounds
        w = 240
        s = w / (x1 - x0)
        h = max(40, int(s * (y1 - y0)))
        surf = pg.Surface((w, h))
        surf.fill((34, 36, 42))
        pts = np.column_stack(
            [(self.scene.path[:, 0] - x0) * s, h - (self.scene.path[:, 1] - y0) * s]
        )
        if self._obstacles is not None:
            self._obstacles.minimap(surf, (x0, y0), s, h)
        pg.draw.lines(surf, TRACK, self.scene.closed, pts.tolist(), 2)
        return surf, (x0, y0, s, h)

    def draw(self, surface, snap: Snapshot | None, fps: float = math.nan) -> None:
        """Draw ``snap`` (or a waiting screen for None) onto ``surface``."""
        pg = self.pg
        surface.fill(BACKGROUND)
        if snap is not None and self.follow:
            self._set_view(snap.position)
        if self._obstacles is not None:
            self._obstacles.draw(surface, self.origin, self.scale, (self.map_w, self.size[1]))
            self._task_path(surface)
        else:
            width = max(3, int(0.08 * self.scale))
            for run in self._visible_runs(self._track_px(), width):
                for ribbon in _ribbons(np.asarray(run), 0.5 * width):
                    pg.draw.polygon(surface, TRACK, ribbon)
        if snap is None:
            self._text(surface, "starting…", (20, 20), TEXT, self.big)
            return
        fan = self.to_screen(snap.fan)
        k = fan.shape[0]
        safe = snap.safe if snap.safe is not None and snap.safe.size == k else None
        for i in range(k):
            color = FAN if safe is None else SAFE if safe[i] else PRUNED
            pg.draw.lines(surface, color, False, fan[i].tolist(), 1)
        if snap.available is not None:
            members = snap.available[(snap.available >= 0) & (snap.available < k)]
            if snap.weights is not None and snap.weights.size == k:
                colors = belief_colors(snap.weights)
                order = members[np.argsort(snap.weights[members])]  # brightest on top
                for i in order:
                    pg.draw.lines(
                        surface, tuple(int(c) for c in colors[i]), False, fan[i].tolist(), 2
                    )
            else:
                for i in members:
                    pg.draw.lines(surface, UNIFORM, False, fan[i].tolist(), 2)
        if len(snap.trail) > 1:
            pg.draw.lines(surface, TRAIL, False, self.to_screen(snap.trail[:, :2]).tolist(), 2)
        if len(snap.selected_path) > 1 and not snap.stopped:
            pg.draw.lines(
                surface, SELECTED, False, self.to_screen(snap.selected_path[:, :2]).tolist(), 4
            )
        self._vehicle(surface, snap)
        self._minimap_draw(surface, snap)
        if self.scene.altitude:
            self._altitude(surface, snap)
        self._hud(surface, snap, fps)

    def _task_path(self, surface) -> None:
        """The task path among obstacles: a thin line (it is no road), its goal circled."""
        pg = self.pg
        for run in self._visible_runs(self._track_px(), 4):
            pg.draw.lines(surface, TRACK, False, run, 2)
        if not self.scene.closed:
            goal = self.to_screen(self.scene.path[-1, :2])
            pg.draw.circle(surface, TRACK, goal.tolist(), max(0.3 * self.scale, 4.0), 2)

    def _vehicle(self, surface, snap: Snapshot) -> None:
        pg = self.pg
        c = self.to_screen(snap.position[:2])
        if self.scene.obstacles is not None and self.scene.footprint_radius > 0:
            radius = max(self.scene.footprint_radius * self.scale, 2.0)
            if snap.contact:
                disc = pg.Surface((2 * radius + 2, 2 * radius + 2), pg.SRCALPHA)
                pg.draw.circle(disc, (*CONTACT, 90), (radius + 1, radius + 1), radius)
                surface.blit(disc, (c[0] - radius - 1, c[1] - radius - 1))
                pg.draw.circle(surface, CONTACT, c.tolist(), radius, 3)
            else:
                pg.draw.circle(surface, FOOTPRINT, c.tolist(), radius, 1)
        r = 9.0
        h = snap.yaw
        tip = c + r * 1.6 * np.array([math.cos(h), -math.sin(h)])
        left = c + r * np.array([math.cos(h + 2.5), -math.sin(h + 2.5)])
        right = c + r * np.array([math.cos(h - 2.5), -math.sin(h - 2.5)])
        pg.draw.polygon(surface, VEHICLE, [tip.tolist(), left.tolist(), right.tolist()])

    def _minimap_draw(self, surface, snap: Snapshot) -> None:
        if not self.follow:
            return
        if self._minimap is None:
            self._minimap, self._mini = self._draw_minimap()
        x0, y0, s, h = self._mini
        at = (self.map_w - self._minimap.get_width() - 10, 10)
        surface.blit(self._minimap, at)
        px = at[0] + (snap.position[0] - x0) * s
        py = at[1] + h - (snap.position[1] - y0) * s
        self.pg.draw.circle(surface, SELECTED, (px, py), 4)

    def _altitude(self, surface, snap: Snapshot) -> None:
        pg = self.pg
        x = self.map_w
        h = self.size[1]
        pg.draw.rect(surface, (34, 36, 42), (x, 0, STRIP_W, h))
        top = max(2.0, 2.0 * self.scene.target_height)

        def sy(z: float) -> float:
            return h - 30 - (h - 60) * min(max(z / top, 0.0), 1.0)

        pg.draw.line(
            surface,
            TRACK,
            (x + 10, sy(self.scene.target_height)),
            (x + STRIP_W - 10, sy(self.scene.target_height)),
            2,
        )
        pg.draw.line(surface, (60, 64, 72), (x + STRIP_W // 2, sy(0)), (x + STRIP_W // 2, sy(top)))
        z = float(snap.position[2])
        pg.draw.circle(surface, VEHICLE, (x + STRIP_W // 2, sy(z)), 7)
        self._text(surface, f"z {z:.2f} m", (x + 6, 8), TEXT)

    def _text(self, surface, text: str, pos, color, font=None) -> None:
        surface.blit((font or self.font).render(text, True, color), pos)

    def _hud(self, surface, snap: Snapshot, fps: float) -> None:
        hud = snap.hud
        lines = []
        if hud.get("condition"):
            lines.append(f"condition  {hud['condition']}")
        if hud.get("label"):
            lines.append(str(hud["label"]))
        lines.append(f"time       {snap.t:6.1f} s")
        if "input_rate_hz" in hud:  # (not in the blinded view: mpteleop.app.blind)
            lines.append(f"input rate {fmt(hud['input_rate_hz'], ' /s', 1)}")
        if "steering_entropy" in hud:
            lines.append(f"steer. ent {fmt(hud['steering_entropy'], '', 3)}")
        lines += [
            f"dist. path {fmt(hud.get('distance_m', math.nan), ' m', 2)}",
            (
                f"lap time   {fmt(hud.get('lap_time_s', math.nan), ' s', 1)}"
                f"  ({fmt(100 * hud.get('progress', math.nan), ' %', 0)})"
            ),
        ]
        if "speed_ms" in hud:  # three axes
            lines.append(f"speed      {fmt(hud['speed_ms'], ' m/s', 2)}")
            lines.append(f"climb      {fmt(hud.get('climb_ms', math.nan), ' m/s', 2)}")
        if not self.blind:
            lines.append(f"frame rate {fmt(fps, ' /s', 0)}")
        if self.scene.obstacles is not None:
            n_safe = hud.get("n_safe")
            lines += [
                f"clearance  {fmt(hud.get('clearance_m', math.nan), ' m', 2)}",
                f"safe       {'–' if n_safe is None else f'{n_safe} of {snap.fan.shape[0]}'}",
                f"contacts   {hud.get('contacts', 0)}",
            ]
            if "stop_reason" in hud:
                lines.append(f"stop       {hud['stop_reason'] or '–'}")
        panel = self.pg.Surface((250, 22 * len(lines) + 12), self.pg.SRCALPHA)
        panel.fill((24, 26, 30, 190))
        surface.blit(panel, (4, 4))
        y = 10
        for line in lines:
            self._text(surface, line, (12, y), TEXT)
            y += 22
        color = TEXT if snap.device_ok else WARN
        self._text(surface, snap.device, (12, self.size[1] - 28), color)
        if snap.stopped:
            self._text(surface, "STOPPED", (self.map_w // 2 - 60, 16), WARN, self.big)
        if snap.done:
            self._text(surface, f"session {snap.done}", (self.map_w // 2 - 150, 56), WARN, self.big)

    def screenshot(self, surface, path) -> None:
        """Save ``surface`` as PNG to ``path``."""
        self.pg.image.save(surface, str(path))
