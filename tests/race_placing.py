"""Putting a race_v0 car where a test wants it, shared by the race rule and damage tests."""

import math

import numpy as np


def place_car(env, index, s, lateral=0.0, heading_offset=0.0, speed=0.0):
    """Car ``index`` of ``env`` at ``s`` metres along the centreline, ``lateral`` metres to its
    left, turned ``heading_offset`` from the track's heading, driving ``speed`` m/s forward."""
    sim = env.sim
    point, heading = sim.track.point_at(np.array([s]))
    normal = np.array([-math.sin(heading[0]), math.cos(heading[0])])
    body = sim.bodies[index]
    body.position = tuple(point[0] + lateral * normal)
    body.angle = float(heading[0]) + heading_offset
    body.velocity = (speed * math.cos(body.angle), speed * math.sin(body.angle))
    sim._read_state()
    sim.track_index = sim.track.project(sim.position).index
