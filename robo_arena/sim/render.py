"""Small headless pygame renderer shared by all robo_arena environments.

Coordinates
-----------
Environments describe a frame in *world* coordinates: metres, x to the right,
y **up**.  ``Renderer`` maps the rectangle ``world_bounds=(xmin, ymin, xmax,
ymax)`` onto the image with one uniform scale (pixels per metre), leaving
``margin`` pixels on every side and centring the world if the aspect ratios
differ.  The y axis is flipped, so world ``ymax`` is at the top rows of the
image.  Only ``text`` takes a pixel position (top-left origin).

Headless behaviour
------------------
pygame is imported lazily (on construction), so importing an environment does
not import pygame.  In ``"rgb_array"`` mode nothing but an off-screen
``pygame.Surface``, ``pygame.draw`` and ``pygame.surfarray`` is used: no window
is ever opened and no display is needed.  ``"human"`` mode opens a window
lazily on the first ``finish()``, pumps events, keeps ``fps`` with a
``pygame.time.Clock`` and blits the off-screen surface onto it.
Per frame: ``begin()``, draw calls, then ``finish()``; ``close()`` at the end.
A pickled or copied renderer gets a new off-screen surface (and no window until it draws).
"""
from __future__ import annotations

import os

import numpy as np

__all__ = ["Renderer", "box_corners", "AGENT_COLOURS", "agent_colour"]

RENDER_MODES = ("rgb_array", "human")

AGENT_COLOURS = (
    (230, 25, 75), (60, 180, 75), (0, 130, 200), (245, 130, 48),
    (145, 30, 180), (70, 240, 240), (240, 50, 230), (210, 245, 60),
    (250, 190, 212), (0, 128, 128), (220, 190, 255), (170, 110, 40),
    (255, 225, 25), (128, 0, 0), (170, 255, 195), (0, 0, 128),
)


def agent_colour(i: int) -> tuple:
    """RGB colour for agent index ``i`` (cycles through ``AGENT_COLOURS``)."""
    return AGENT_COLOURS[int(i) % len(AGENT_COLOURS)]


def box_corners(centres, headings, length: float, width: float) -> np.ndarray:
    """Corners (K, 4, 2) of rotated rectangles; ``length`` lies along the heading.

    Corner order (body frame): front-left, rear-left, rear-right, front-right.
    """
    c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
    th = np.asarray(headings, dtype=np.float64).reshape(-1)
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])  # (4, 2)
    cos, sin = np.cos(th)[:, None], np.sin(th)[:, None]              # (K, 1)
    x = local[None, :, 0] * cos - local[None, :, 1] * sin
    y = local[None, :, 0] * sin + local[None, :, 1] * cos
    return np.stack([x, y], axis=-1) + c[:, None, :]


def _import_pygame():
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as e:  # pragma: no cover - depends on environment
        raise ImportError(
            "robo_arena rendering needs pygame; install it with `pip install pygame`"
        ) from e
    return pygame


def _rgb(c) -> tuple:
    return tuple(int(v) for v in np.asarray(c).reshape(-1)[:3])


def _colour_list(colours, k: int) -> list:
    arr = np.asarray(colours)
    if arr.ndim == 1:  # one colour for all
        return [_rgb(arr)] * k
    return [_rgb(arr[i % len(arr)]) for i in range(k)]


class Renderer:
    """Draws world-coordinate primitives onto an off-screen pygame surface."""

    def __init__(self, world_bounds, width: int = 640, height: int | None = None,
                 margin: int = 10, background=(255, 255, 255),
                 render_mode: str = "rgb_array", fps: int = 30):
        if render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode={render_mode!r} is not supported; allowed: {RENDER_MODES}")
        xmin, ymin, xmax, ymax = (float(v) for v in world_bounds)
        if not (xmax > xmin and ymax > ymin):
            raise ValueError(f"world_bounds must have xmax>xmin and ymax>ymin, got {world_bounds}")
        self.render_mode, self.fps, self.margin = render_mode, fps, int(margin)
        self.background = _rgb(background)
        self.world_bounds = (xmin, ymin, xmax, ymax)
        self.width = int(width)
        inner_w = self.width - 2 * self.margin
        if height is None:
            self.scale = inner_w / (xmax - xmin)
            self.height = int(round((ymax - ymin) * self.scale)) + 2 * self.margin
        else:
            self.height = int(height)
            self.scale = min(inner_w / (xmax - xmin), (self.height - 2 * self.margin) / (ymax - ymin))
        if self.scale <= 0:
            raise ValueError("width/height must exceed 2 * margin")
        # centre the world inside the image (pixels per metre = self.scale)
        self._ox = 0.5 * (self.width - (xmax - xmin) * self.scale) - xmin * self.scale
        self._oy = 0.5 * (self.height + (ymax - ymin) * self.scale) + ymin * self.scale
        self._pg = _import_pygame()
        self.surface = self._pg.Surface((self.width, self.height))
        self.surface.fill(self.background)
        self._window = self._clock = None
        self._fonts: dict = {}
        self._fonts_ok: bool | None = None

    def __getstate__(self) -> dict:
        # pygame objects (module, surfaces, window, clock, fonts) neither pickle nor copy; a copy
        # gets a fresh surface and opens its own window, and every frame is drawn anew by begin().
        skip = ("_pg", "surface", "_window", "_clock", "_fonts", "_fonts_ok")
        return {k: v for k, v in self.__dict__.items() if k not in skip}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._pg = _import_pygame()
        self.surface = self._pg.Surface((self.width, self.height))
        self.surface.fill(self.background)
        self._window = self._clock = None
        self._fonts = {}
        self._fonts_ok = None

    # ------------------------------------------------------------ transforms
    def world_to_pixels(self, points) -> np.ndarray:
        """(N, 2) world metres -> (N, 2) int pixel (column, row); y flipped."""
        p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        out = np.empty(p.shape, dtype=np.int64)
        out[:, 0] = np.rint(self._ox + p[:, 0] * self.scale)
        out[:, 1] = np.rint(self._oy - p[:, 1] * self.scale)
        return out

    def _px(self, points) -> list:
        return self.world_to_pixels(points).tolist()

    def _len_px(self, metres: float) -> int:
        return max(1, int(round(float(metres) * self.scale)))

    # ------------------------------------------------------------ drawing
    def begin(self) -> None:
        """Clear the frame to the background colour."""
        self.surface.fill(self.background)

    def polyline(self, points, colour, width_px: int = 1, closed: bool = False) -> None:
        pts = self._px(points)
        if len(pts) >= 2:
            self._pg.draw.lines(self.surface, _rgb(colour), closed, pts, int(width_px))

    def polygon(self, points, colour, width_px: int = 0) -> None:
        """Polygon from (N, 2) world points; filled when ``width_px == 0``."""
        pts = self._px(points)
        if len(pts) >= 3:
            self._pg.draw.polygon(self.surface, _rgb(colour), pts, int(width_px))
        elif len(pts) == 2:
            self._pg.draw.line(self.surface, _rgb(colour), pts[0], pts[1], max(1, int(width_px)))

    def polygons(self, polys, colours, width_px: int = 0) -> None:
        """Many polygons (K, N, 2), e.g. ``box_corners`` output; one colour or (K, 3)."""
        polys = np.asarray(polys, dtype=np.float64)
        if polys.size == 0:
            return
        k, n = polys.shape[0], polys.shape[1]
        pix = self.world_to_pixels(polys.reshape(-1, 2)).reshape(k, n, 2).tolist()
        draw, surf, w = self._pg.draw.polygon, self.surface, int(width_px)
        for pts, col in zip(pix, _colour_list(colours, k)):
            draw(surf, col, pts, w)

    def circle(self, centre, radius_m: float, colour, width_px: int = 0) -> None:
        c = self._px(centre)[0]
        self._pg.draw.circle(self.surface, _rgb(colour), c, self._len_px(radius_m), int(width_px))

    def circles(self, centres, radius_m: float, colours, width_px: int = 0) -> None:
        pix = self._px(centres)
        r, draw, surf, w = self._len_px(radius_m), self._pg.draw.circle, self.surface, int(width_px)
        for c, col in zip(pix, _colour_list(colours, len(pix))):
            draw(surf, col, c, r, w)

    def line(self, a, b, colour, width_px: int = 1) -> None:
        pa, pb = self._px(np.stack([np.asarray(a, float).reshape(2), np.asarray(b, float).reshape(2)]))
        self._pg.draw.line(self.surface, _rgb(colour), pa, pb, int(width_px))

    def lines(self, a, b, colour, width_px: int = 1) -> None:
        """K segments a[i] -> b[i] (e.g. rays); one colour or (K, 3)."""
        pa, pb = self._px(a), self._px(b)
        draw, surf, w = self._pg.draw.line, self.surface, int(width_px)
        for p, q, col in zip(pa, pb, _colour_list(colour, len(pa))):
            draw(surf, col, p, q, w)

    def text(self, s: str, pixel_pos, colour=(0, 0, 0), size: int = 14) -> None:
        """Text at a *pixel* position (top-left); skipped silently without fonts."""
        if self._fonts_ok is None:
            try:
                self._pg.font.init()
                self._fonts_ok = bool(self._pg.font.get_init())
            except Exception:
                self._fonts_ok = False
        if not self._fonts_ok:
            return
        try:
            font = self._fonts.get(size)
            if font is None:
                font = self._fonts[size] = self._pg.font.Font(None, int(size))
            img = font.render(str(s), True, _rgb(colour))
            self.surface.blit(img, (int(pixel_pos[0]), int(pixel_pos[1])))
        except Exception:
            self._fonts_ok = False

    # ------------------------------------------------------------ output
    def finish(self):
        """rgb_array: return (H, W, 3) uint8 array; human: show the frame, return None."""
        if self.render_mode == "rgb_array":
            tobytes = getattr(self._pg.image, "tobytes", None)
            if tobytes is not None:  # row-major RGB bytes: already (H, W, 3), ~4x faster
                buf = bytearray(tobytes(self.surface, "RGB"))
                return np.frombuffer(buf, np.uint8).reshape(self.height, self.width, 3)
            arr = self._pg.surfarray.array3d(self.surface)  # (W, H, 3)
            return np.ascontiguousarray(arr.transpose(1, 0, 2), dtype=np.uint8)
        pg = self._pg
        if self._window is None:
            pg.display.init()
            self._window = pg.display.set_mode((self.width, self.height))
            pg.display.set_caption("robo_arena")
            self._clock = pg.time.Clock()
        pg.event.pump()
        self._window.blit(self.surface, (0, 0))
        pg.display.flip()
        if self.fps:
            self._clock.tick(self.fps)
        return None

    def close(self) -> None:
        """Close the window if one was opened; safe to call repeatedly."""
        if self._window is not None:
            try:
                self._pg.display.quit()
            finally:
                self._window = self._clock = None
