"""Drawing a rover frame with the shared renderer: floor, line, zone, beacon, boxes, rovers."""

from __future__ import annotations

import numpy as np

from robo_arena.envs.rover.arena import GOAL_RADIUS, LINE_WIDTH
from robo_arena.sim.render import Renderer, agent_colour

FLOOR = (250, 250, 245)
WALL_COLOUR = (60, 60, 60)
LINE_COLOUR = (20, 20, 20)
ZONE_COLOUR = (120, 200, 120)
BOX_COLOUR = (170, 120, 60)
BEACON_LIT = (255, 200, 0)
BEACON_UNLIT = (150, 150, 150)
BEACON_RADIUS = 0.03  # m, as drawn
DONE_COLOUR = (180, 180, 180)


class RoverRenderer:
    """Renders a :class:`~robo_arena.envs.rover.simulation.RoverSimulation`."""

    def __init__(self, floor, render_mode: str, fps: float, width: int = 400):
        self.floor = floor
        pad = 0.02  # m around the walls
        w, h = floor.size
        self.renderer = Renderer((-pad, -pad, w + pad, h + pad), width=width, background=(255, 255, 255),
                                 render_mode=render_mode, fps=fps)
        self._floor = np.array([[[0, 0], [w, 0], [w, h], [0, h]]], float)
        self._boxes = floor.box_corners()
        self._line_px = max(2, round(LINE_WIDTH * self.renderer.scale))

    def draw(self, sim) -> np.ndarray | None:
        r, floor = self.renderer, self.floor
        r.begin()
        r.polygons(self._floor, FLOOR)
        r.polyline(self._floor[0], WALL_COLOUR, width_px=3, closed=True)
        r.circle(floor.goal, GOAL_RADIUS, ZONE_COLOUR)
        for route in floor.routes.values():
            r.polyline(route.points, LINE_COLOUR, width_px=self._line_px)
        r.circle(floor.beacon, BEACON_RADIUS, BEACON_LIT if sim.beacon else BEACON_UNLIT)
        r.circle(floor.beacon, BEACON_RADIUS, WALL_COLOUR, width_px=1)
        r.polygons(self._boxes, BOX_COLOUR)
        radius = sim.spec.radius
        colours = [agent_colour(i) if sim.alive[i] else DONE_COLOUR for i in range(sim.n)]
        r.circles(sim.position, radius, colours)
        tips = sim.position + radius * np.column_stack([np.cos(sim.heading), np.sin(sim.heading)])
        r.lines(sim.position, tips, (255, 255, 255), 2)
        state = "lit: route A" if sim.beacon else "unlit: route B"
        r.text(f"t {sim.steps * sim.dt:5.1f} s  beacon {state}  in zone {int(sim.reached.sum())}/{sim.n}",
               (8, 4), (0, 0, 0))
        return r.finish()

    def close(self) -> None:
        self.renderer.close()
