"""Drawing a phototaxis frame with the shared renderer: walls, obstacles, light, robots, paths."""

from __future__ import annotations

import numpy as np

from robo_arena.envs.phototaxis import sensors
from robo_arena.sim.render import Renderer, agent_colour

FLOOR = (245, 245, 240)
WALL_COLOUR = (60, 60, 60)
BOX_COLOUR = (120, 120, 130)
LIGHT_COLOUR = (250, 200, 0)
RAY_COLOUR = (200, 200, 200)
RAY_HIT = (230, 120, 40)


class PhototaxisRenderer:
    """Renders a :class:`~robo_arena.envs.phototaxis.simulation.PhototaxisSimulation`.

    Keeps each robot's path since the start of the run (the lines of seed 001 Fig. 5)."""

    def __init__(self, layout, render_mode: str, fps: float, width: int = 560):
        self.layout = layout
        pad = 0.02  # m around the walls
        w, h = layout.width, layout.height
        self.renderer = Renderer((-pad, -pad, w + pad, h + pad), width=width, background=(255, 255, 255),
                                 render_mode=render_mode, fps=fps)
        self._floor = np.array([[0.0, 0.0], [w, 0.0], [w, h], [0.0, h]])
        self._boxes = layout.box_corners()
        self._paths: list[list[np.ndarray]] = []
        self._last_step = -1

    def draw(self, sim) -> np.ndarray | None:
        if sim.steps <= self._last_step or not self._paths:
            self._paths = [[p.copy()] for p in sim.position]
        elif sim.steps != self._last_step:
            for path, p, alive in zip(self._paths, sim.position, sim.alive):
                if alive:
                    path.append(p.copy())
        self._last_step = sim.steps
        r = self.renderer
        r.begin()
        r.polygon(self._floor, FLOOR)
        r.polyline(self._floor, WALL_COLOUR, width_px=3, closed=True)
        r.polygons(self._boxes, BOX_COLOUR)
        light = sim.layout.light
        r.circle(light, sim.config.light_radius, LIGHT_COLOUR, width_px=1)
        r.circle(light, 0.012, LIGHT_COLOUR)
        for i, path in enumerate(self._paths):
            if len(path) > 1:
                r.polyline(np.array(path), agent_colour(i), 1)
        radius = sim.spec.radius
        live = np.flatnonzero(sim.alive)
        if len(live):
            p, h = sim.position[live], sim.heading[live]
            angles = h[:, None] + sensors.DISTANCE_ANGLES
            unit = np.stack([np.cos(angles), np.sin(angles)], axis=-1)
            reading = sim.distance_obs[live]
            length = radius + sim.config.sensor_range * np.where(reading > 0, 1.0 - reading, 1.0)
            tips = p[:, None, :] + length[..., None] * unit
            colours = np.where((reading > 0).reshape(-1, 1), RAY_HIT, RAY_COLOUR)
            r.lines(np.repeat(p, sensors.N_DISTANCE, axis=0), tips.reshape(-1, 2), colours, 1)
            r.circles(p, radius, [agent_colour(i) for i in live])
            r.lines(p, p + radius * np.column_stack([np.cos(h), np.sin(h)]), (255, 255, 255), 2)
        done = int(sim.reached.sum())
        r.text(f"step {sim.steps}/{sim.config.max_steps}  at the light {done}/{sim.n}", (8, 4), (0, 0, 0))
        return r.finish()

    def close(self) -> None:
        self.renderer.close()
