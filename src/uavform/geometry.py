"""The scenario's object geometry, defined once: the objects are the UAVs (columns 0..n-1)
and then the obstacles, each with its radius r_k (r for a UAV); a UAV's collision region
around object k is the ball (or, under the horizontal reading, the cylinder) of radius
r + r_k; its detection and safety regions add R and r_safe to r_k. The law, the simulation,
the metrics and the reports take their radii from here."""

from __future__ import annotations

import numpy as np

from uavform.config.scenario import Scenario


def object_radii(sc: Scenario) -> np.ndarray:
    """r_k of every object (m,): r for each UAV, then each obstacle's radius."""
    return np.concatenate([np.full(sc.n_uav, sc.radii.uav_m), sc.obstacle_radii()])


def collision_radii(sc: Scenario) -> np.ndarray:
    """r + r_k (m,): a UAV closer than this to object k's centre has collided with it."""
    return sc.radii.uav_m + object_radii(sc)


def detection_radii(sc: Scenario) -> np.ndarray:
    """R + r_k (m,): the detection region of the paper's avoidance term around each object."""
    return sc.radii.detection_m + object_radii(sc)


def safety_radii(sc: Scenario) -> np.ndarray:
    """r_safe + r_k (m,): the safety circle the avoidance tangents are drawn to."""
    return sc.radii.safe_m + object_radii(sc)


class ObjectGeometry:
    """The objects of a scenario as the simulation sees them: the UAVs (columns 0..n-1), then
    the obstacles; their radii, collision radii r + r_k and sensor radii (range + r_k)."""

    def __init__(self, scenario: Scenario):
        sc = scenario
        self.n = sc.n_uav
        self.obstacle_centers = sc.obstacle_centers()
        self.radius = object_radii(sc)  # r_k, (m,)
        self.collision_radius = collision_radii(sc)
        self.sensor_range_m = sc.sensor_range_m()
        self.sensor_radius = self.sensor_range_m + self.radius
        self.horizontal = sc.readings.avoidance_distance == "horizontal"
        self.readings = sc.readings  # the distance reading the collision tracker applies
        self.not_self = ~np.eye(self.n, len(self.radius), dtype=bool)
        # the object centres (3,m) by axis: the obstacles' fixed, the UAVs' written by sight()
        self._centers_by_axis = np.empty((3, self.m))
        self._centers_by_axis[:, self.n:] = self.obstacle_centers.T

    @property
    def m(self) -> int:
        return len(self.radius)

    def centers(self, p: np.ndarray) -> np.ndarray:
        """Object centres (m,3) with the UAVs at ``p``."""
        return np.concatenate([p, self.obstacle_centers], axis=0)

    object_centers = centers  # the name sim/collisions.py asks a geometry for

    def measure(self, p: np.ndarray):
        """True 3-D centre distances (n,m) of every UAV to every object (0 to itself), and
        which objects each UAV's sensor reaches (n,m)."""
        _, d3, visible = self.sight(p)
        return d3, visible

    def sight(self, p: np.ndarray):
        """(d_xy, d3, visible): the horizontal and 3-D lengths (n,m) of the lines of sight from
        every UAV to every object centre, and :meth:`measure`'s visibility."""
        # coordinate by coordinate, (3,1,m) - (3,n,1): the same differences as the (m,3) centres
        # less the (n,3) positions, without numpy's slow inner loop over an axis of length 3
        centers = self._centers_by_axis
        centers[:, : self.n] = p.T
        rel = centers[:, None, :] - centers[:, : self.n, None]
        d_xy = np.hypot(rel[0], rel[1])
        d3 = np.hypot(d_xy, rel[2])
        visible = ((d_xy if self.horizontal else d3) <= self.sensor_radius) & self.not_self
        return d_xy, d3, visible
