"""The optimal formation law (43) of Wang & Xin (2013), vectorised over UAVs.

    U = -(w_p/w_c) (L x I3)(p - sigma) - (w_v/w_c) (L x I3) v - 1/(2 w_c^2) dg/dv,
    g = g_tr + g_a.

Tracking (37)-(38), for the UAVs with access to the reference p_ref(t) = p0 + v_ref t:
    dg_tr/dv_i = 2 w_tp w_tv (p_i - p_ref) + 2 w_tv^2 (v_i - v_ref)
(p_i - p_ref, not p_i - sigma_i - p_ref: the paper's reference starts at UAV 1's slot.)

Avoidance (39)-(42), for UAV i and each object k (every obstacle, every other UAV):
    reaction region r + rk < d <= R + rk:
        g_ik = ((R + rk)^2 - d^2)^2 / (d^2 - (r + rk)^2)^2 * |v_i^xy - v_ak|^2,
        v_ak = e e^T v_i^xy, e the horizontal unit tangent from the UAV to the safety circle
        of radius rk + r_safe around the object,
        dg_ik/dv_i^xy = 2 coef (v_i^xy - v_ak),  dg_ik/dv_h = 0.
    safety region d > R + rk: 0.  Collision region d <= r + rk: the law is undefined. Under
    ``faults.on_collision: stop`` (default) the run ends there and the pair does not act at
    the last logged tick; under ``continue`` the coefficient inside is held at its value at
    d = (r + rk)(1 + COLLISION_HOLD_GAP), the tangent construction unchanged (inside the
    safety circle it is perpendicular to the line of sight), so the term keeps steering the
    UAV along the region's edge instead of vanishing; outside the region nothing changes.

Interpretations (each a field of ``Readings``, recorded in every run's output):

* ``tangent_side``: the paper gives the tangent angle as angle(LOS, x) -/+ asin((r_safe + rk)/d)
  for the two sides of the x line through the UAV. ``"literal"`` reads both cases with (41)-(42)
  as printed, which selects the same rotational sense for both: the tangent is always at
  LOS - delta, so a UAV flying along +x always deflects toward -y. ``"mirrored"`` deflects
  away from the object's side: LOS - delta for an object on the +y side, LOS + delta on the
  -y side (ties go to the literal choice).
* ``tangent_reference``: which side an object is on, measured from the x axis (the paper)
  or from the UAV's own horizontal heading (the generalisation for formations not flying
  along x). Only ``mirrored`` depends on it.
* ``avoidance_distance``: d is the 3-D centre distance (the regions are sets in R^3) or the
  horizontal one (Fig. 4 is planar). The tangent construction itself is planar and always
  uses the horizontal distance; when the UAV is inside the safety circle (d_xy <= rk + r_safe)
  the tangent half-angle is taken as 90 deg (tangent perpendicular to the line of sight).
* ``avoid_uavs``: every other UAV within detection range acts (sensing) or only graph
  neighbours (communication); obstacles always act when within range.
* ``objects_behind``: the printed law has no ahead/behind test (``"act"``); ``"ignore"`` drops
  objects whose horizontal line of sight is more than 90 deg off the UAV's horizontal velocity.
"""

from __future__ import annotations

import math
from typing import Annotated

import numpy as np
from pydantic import Field

from uavform import geometry
from uavform.config.scenario import Scenario
from uavform.guidance import elementwise
from uavform.laws.base import Law, LawInput, LawOutput, NoParams, register

COLLISION_HOLD_GAP = 0.01  # inside a collision region (on_collision: continue), as a fraction of r + rk
# up to this many candidate pairs (acting on and seen) the avoidance is summed in Python floats (the same floats as
# on arrays: + - * / and sqrt are correctly rounded either way); beyond, on arrays
FLOAT_PAIRS = 16


class WangXin2013Params(NoParams):
    """The paper's law takes one optional param, not in the paper: ``drop_silent_after_s``,
    after which a neighbour whose link has been silent is left out of the consensus (as if
    its edge were gone). None, the default, is the law as printed: it holds what it last
    heard, however old."""

    drop_silent_after_s: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None


@register("wang_xin_2013")
class WangXin2013(Law):
    """Law (43) for one scenario; columns of the object arrays are the UAVs, then obstacles.
    Its interpretations are the scenario's ``readings``; its one param is about link
    silence (:class:`WangXin2013Params`)."""

    Params = WangXin2013Params

    def __init__(self, scenario: Scenario, params=None):
        super().__init__(scenario, WangXin2013Params() if params is None else params)
        self.drop_silent_after_s = self.params.drop_silent_after_s
        sc = scenario
        self.n = sc.n_uav
        self.laplacian = sc.laplacian()
        self.offsets = sc.offsets()
        w = sc.weights
        self.k_p = w.w_p / w.w_c
        self.k_v = w.w_v / w.w_c
        self.k_g = 1.0 / (2.0 * w.w_c**2)
        self.w_tp, self.w_tv = w.w_tp, w.w_tv
        self.reference_mask = sc.reference_mask()
        self._reference_rows = self.reference_mask[:, None]
        # (38)'s two gains as tracking_gradient forms them (left to right: the same floats)
        self._position_gain, self._velocity_gain = 2 * self.w_tp * self.w_tv, 2 * self.w_tv**2
        self.ref_start = np.array(sc.reference.start_m, dtype=float)
        self.ref_velocity = np.array(sc.reference.velocity_mps, dtype=float)
        self.obstacle_centers = sc.obstacle_centers()
        rbar = geometry.object_radii(sc)
        self.collision_radius = geometry.collision_radii(sc)  # (m,)
        self.detection_radius = geometry.detection_radii(sc)
        self.safe_radius = geometry.safety_radii(sc)
        self.readings = sc.readings
        m = len(rbar)
        acts = np.ones((self.n, m), dtype=bool)
        acts[:, : self.n] = ~np.eye(self.n, dtype=bool)
        if sc.readings.avoid_uavs == "neighbours":
            acts[:, : self.n] &= self.laplacian < 0
        self.acts = acts
        # where the coefficient is held inside a collision region (None: the pair does not act)
        self.hold_distance = (self.collision_radius * (1.0 + COLLISION_HOLD_GAP)
                              if sc.faults.on_collision == "continue" else None)
        self.float_pairs = FLOAT_PAIRS  # tests set it to 0 or beyond any count to fly either path
        self._obstacles_floats = self.obstacle_centers.tolist()
        # per object: (R + rk, r + rk, r_safe + rk, hold distance or None) as floats
        self._radii_floats = list(zip(self.detection_radius.tolist(), self.collision_radius.tolist(),
                                      self.safe_radius.tolist(),
                                      [None] * m if self.hold_distance is None else self.hold_distance.tolist()))

    def reference(self, t: float):
        """The exact reference (p_ref(t), v_ref)."""
        return self.ref_start + self.ref_velocity * t, self.ref_velocity

    def object_centers(self, p: np.ndarray) -> np.ndarray:
        """Exact object centres (m,3) with the UAVs at ``p``."""
        return np.concatenate([p, self.obstacle_centers], axis=0)

    # --- the two penalties and their velocity gradients ---------------------------------
    def tracking_gradient(self, p, v, t, reference=None):
        """dg_tr/dv (38) per UAV (zero for UAVs without reference access); ``reference`` may
        give the (p_ref, v_ref) each UAV knows, (n,3) each, instead of the exact one."""
        if reference is None:
            p_ref, v_ref = self.reference(t)
            grad = 2 * self.w_tp * self.w_tv * (p - p_ref) + 2 * self.w_tv**2 * (v - v_ref)
            return grad * self.reference_mask[:, None]
        p_ref, v_ref = reference  # NaN rows for the UAVs without access: they have no reference
        grad = self._position_gain * (p - p_ref) + self._velocity_gain * (v - v_ref)
        return np.where(self._reference_rows, grad, 0.0)

    def tracking_penalty(self, p, v, t):
        """g_tr (37) per UAV (zero without reference access), with the exact reference."""
        p_ref, v_ref = self.reference(t)
        e = self.w_tp * (p - p_ref) + self.w_tv * (v - v_ref)  # the quadratic form is a square
        return np.sum(e * e, axis=1) * self.reference_mask

    def _geometry(self, p, v, seen=None, visible=None, sight=None):
        """The pairs (uav, obj) the avoidance may act on (those the UAV acts on and sees), (k,)
        each, with their line of sight rel (k,3), the distance d of the reading and d_xy (k,).
        ``sight``: the (d_xy, d3) (n,m) of the objects, when the simulation measured them
        already (they are then exact: ``seen`` is None)."""
        uav, obj = self._candidates(visible)
        return (uav, obj, *self._lines(p, seen, sight, uav, obj))

    def _candidates(self, visible=None):
        """The pairs (uav, obj), (k,) each, that the law acts on and that the UAV sees, in
        row-major order (np.nonzero's, from the flat indices: a fraction of its cost)."""
        acting = self.acts if visible is None else self.acts & visible
        flat = acting.ravel().nonzero()[0]
        if not len(flat):  # none (most ticks of a formation): the empty indices as they are
            return flat, flat
        return np.divmod(flat, acting.shape[1])

    def _lines(self, p, seen, sight, uav, obj):
        """(rel (k,3), d, d_xy (k,)) of pairs, as :meth:`_geometry`."""
        # line of sight, UAV -> object (each element as if the whole (n,m) were measured)
        rel = (self.object_centers(p)[obj] if seen is None else seen[uav, obj]) - p[uav]
        if sight is not None:  # the simulation's lengths of the same lines (seen is None)
            d_xy, d3 = sight[0][uav, obj], sight[1][uav, obj]
        else:
            d_xy = np.hypot(rel[:, 0], rel[:, 1])
            d3 = np.hypot(d_xy, rel[:, 2])
        return rel, (d3 if self.readings.avoidance_distance == "3d" else d_xy), d_xy

    def _acts_on(self, d, rel_x, rel_y, detection, collision, vx, vy):
        """(in detection region, acting) of pairs at distance d with the object's radii R + rk,
        r + rk and the UAV's horizontal velocity: arrays or floats (``&`` and the comparisons
        read the same on both)."""
        in_detection = d <= detection
        active = in_detection if self.hold_distance is not None else in_detection & (d > collision)
        if self.readings.objects_behind == "ignore":
            active = active & (rel_x * vx + rel_y * vy > 0)
        return in_detection, active

    def _tangents(self, ops, rel_x, rel_y, d_xy, safe_radius, vx, vy):
        """Unit tangents (ex, ey) of active pairs from the line of sight (rel_x, rel_y), its
        length d_xy, the safety radius of the pair's object and the UAV's (vx, vy): each either
        (k,) arrays or floats, with the matching ``ops`` (``elementwise.ARRAY``, ``elementwise.FLOAT``).

        The line of sight u rotated by -side x delta, sin(delta) = (r_k + r_safe) / d_xy, without
        trigonometric calls: e = (u_x c + side s u_y, u_y c - side s u_x), c = cos(delta). An
        object straight above or below (d_xy = 0) has its line of sight taken along x.
        """
        above = d_xy == 0
        d_safe = ops.where(above, 1.0, d_xy)
        ux = ops.where(above, 1.0, rel_x / d_safe)
        uy = rel_y / d_safe
        sin_d = ops.where(above, 1.0, ops.minimum(safe_radius / d_safe, 1.0))
        cos_d = ops.sqrt(1.0 - sin_d * sin_d)
        if self.readings.tangent_side == "literal":
            side = 1.0
        else:
            if self.readings.tangent_reference == "x_axis":
                lateral = rel_y
            else:  # the object's side of the UAV's own horizontal heading
                lateral = vx * rel_y - vy * rel_x
            side = ops.where(lateral >= 0, 1.0, -1.0)
        sin_s = side * sin_d
        return ux * cos_d + sin_s * uy, uy * cos_d - sin_s * ux

    def _pair_terms(self, ops, d, rel_x, rel_y, d_xy, detection, collision, safe, hold, vx, vy):
        """(coef, perp_x, perp_y) of active pairs: the coefficient of (39)-(42) and v_xy - v_ak,
        from each pair's distance d, line of sight, its object's radii (``hold``: the distance
        the coefficient is held at inside the collision region, None when it is not) and the
        UAV's horizontal velocity; arrays or floats as in :meth:`_tangents`."""
        if hold is not None:
            d = ops.where(d > collision, d, hold)
        d2 = d * d
        coef = ops.square(detection * detection - d2) / ops.square(d2 - collision * collision)
        ex, ey = self._tangents(ops, rel_x, rel_y, d_xy, safe, vx, vy)
        along = ex * vx + ey * vy
        return coef, vx - along * ex, vy - along * ey

    def avoidance_terms(self, p, v):
        """Penalty g_a per UAV (n,), its velocity gradient (n,3), detection mask (n,m) and the
        distances d (n,m, inf for the pairs that never act), all objects seen exactly."""
        n, m = len(p), len(self.detection_radius)
        uav, obj, rel, d_pair, _ = self._geometry(p, v)
        in_pair, _ = self._acts_on(d_pair, rel[:, 0], rel[:, 1], self.detection_radius[obj],
                                   self.collision_radius[obj], v[uav, 0], v[uav, 1])
        penalty, grad = self._avoidance(p, v, with_penalty=True)
        d, in_detection = np.full((n, m), np.inf), np.zeros((n, m), dtype=bool)
        d[uav, obj], in_detection[uav, obj] = d_pair, in_pair
        return penalty, grad, in_detection, d

    def _avoidance(self, p, v, seen=None, visible=None, sight=None, with_penalty=False):
        """The velocity gradient of g_a (n,3) (and the penalty g_a (n,) ``with_penalty``, else None)."""
        uav, obj = self._candidates(visible)
        n = len(v)
        grad = np.zeros(v.shape)
        if not len(uav):  # nothing acted on is seen: no pair can act (the zeros either path leaves)
            return (np.zeros(n) if with_penalty else None), grad
        if len(uav) <= self.float_pairs:
            try:
                return self._avoidance_floats(p, v, seen, sight, uav, obj, grad, with_penalty)
            except (ZeroDivisionError, ValueError):  # a step numpy turns into inf or NaN: its path
                pass
        rel, d, d_xy = self._lines(p, seen, sight, uav, obj)
        vx, vy = v[uav, 0], v[uav, 1]
        _, active = self._acts_on(d, rel[:, 0], rel[:, 1], self.detection_radius[obj],
                                  self.collision_radius[obj], vx, vy)
        if not active.any():  # few pairs are ever in a reaction region: work on those only
            return (np.zeros(n) if with_penalty else None), grad
        uav, obj, rel, vx, vy = uav[active], obj[active], rel[active], vx[active], vy[active]
        coef, perp_x, perp_y = self._pair_terms(
            elementwise.ARRAY, d[active], rel[:, 0], rel[:, 1], d_xy[active], self.detection_radius[obj],
            self.collision_radius[obj], self.safe_radius[obj],
            None if self.hold_distance is None else self.hold_distance[obj], vx, vy)
        # bincount sums each UAV's pairs in order from 0.0, as np.add.at into zeros would
        twice = 2 * coef
        grad[:, 0] = np.bincount(uav, twice * perp_x, n)
        grad[:, 1] = np.bincount(uav, twice * perp_y, n)
        penalty = np.bincount(uav, coef * (perp_x * perp_x + perp_y * perp_y), n) if with_penalty else None
        return penalty, grad

    def _avoidance_floats(self, p, v, seen, sight, uav, obj, grad, with_penalty):
        """:meth:`_avoidance` for a few candidate pairs, pair by pair in Python floats: the
        same operations in the same order as on arrays, so the same floats, without the fixed
        cost of some fifty numpy calls on tiny arrays."""
        n = len(v)
        gx, gy, penalty = {}, {}, {}  # per UAV with an acting pair, each sum from 0.0 as bincount's
        radii = self._radii_floats
        pairs = (uav, obj)
        uav, obj = uav.tolist(), obj.tolist()
        if sight is not None:  # the lengths read pair by pair from the simulation's (n,m) measurement
            d_xy_all, d3_all = sight
            d_all = d3_all if self.readings.avoidance_distance == "3d" else d_xy_all
            n_uav, obstacles = len(p), self._obstacles_floats
            lines = [((p.item(k, 0) if k < n_uav else obstacles[k - n_uav][0]) - p.item(i, 0),
                      (p.item(k, 1) if k < n_uav else obstacles[k - n_uav][1]) - p.item(i, 1),
                      d_all.item(i, k), d_xy_all.item(i, k)) for i, k in zip(uav, obj)]
        else:  # numpy's hypot on the pairs
            rel, d, d_xy = self._lines(p, seen, None, *pairs)
            lines = [(r[0], r[1], dk, dxy) for r, dk, dxy in zip(rel.tolist(), d.tolist(), d_xy.tolist())]
        for i, k, (rx, ry, dk, dxy) in zip(uav, obj, lines):
            detection, collision, safe, hold = radii[k]
            vx, vy = v.item(i, 0), v.item(i, 1)
            if not self._acts_on(dk, rx, ry, detection, collision, vx, vy)[1]:
                continue
            coef, perp_x, perp_y = self._pair_terms(elementwise.FLOAT, dk, rx, ry, dxy, detection, collision, safe,
                                                    hold, vx, vy)
            twice = 2 * coef
            gx[i] = gx.get(i, 0.0) + twice * perp_x
            gy[i] = gy.get(i, 0.0) + twice * perp_y
            penalty[i] = penalty.get(i, 0.0) + coef * (perp_x * perp_x + perp_y * perp_y)
        for i in gx:  # few rows: element by element
            grad[i, 0], grad[i, 1] = gx[i], gy[i]
        if not with_penalty:
            return None, grad
        total = np.zeros(n)
        total[list(penalty)] = list(penalty.values())
        return total, grad

    def consensus(self, p, v, neighbours=None):
        """The two Laplacian terms of (43). ``neighbours`` may give (view_p, view_v), (n,n,3):
        row i is what UAV i knows of each neighbour, instead of their exact states."""
        if neighbours is None:
            return -self.k_p * (self.laplacian @ (p - self.offsets)) - self.k_v * (self.laplacian @ v)
        view_p, view_v = neighbours
        adj = -self.laplacian * ~np.eye(self.n, dtype=bool)
        unknown = np.isnan(view_p).any(axis=-1) | np.isnan(view_v).any(axis=-1)
        if (unknown & (adj != 0)).any():
            # a neighbour the UAV has no view of (a law that drops silent links): left out of
            # the consensus, as if the edge were not there (the paper's law never sees one)
            adj = np.where(unknown, 0.0, adj)
        deg = adj.sum(axis=1)[:, None]
        linked = (adj != 0)[:, :, None]  # the views of non-neighbours are NaN: unknown, and unused
        rel_p = deg * (p - self.offsets) - np.einsum("ij,ijk->ik", adj,
                                                     np.where(linked, view_p - self.offsets[None], 0.0))
        rel_v = deg * v - np.einsum("ij,ijk->ik", adj, np.where(linked, view_v, 0.0))
        return -self.k_p * rel_p - self.k_v * rel_v

    def __call__(self, inp: LawInput) -> LawOutput:
        """U (43) for every UAV from what it knows: its own navigated (p, v), its neighbours
        over the links, the reference if it has access, the objects it sees."""
        p, v = inp.p, inp.v
        sight = inp.sight
        seen = None if sight is not None else inp.object_p  # the simulation's sight is of object_p
        grad_a = self._avoidance(p, v, seen, inp.visible, sight)[1]
        avoidance = -self.k_g * grad_a
        neighbours = None if inp.exact_links else (inp.neighbour_p, inp.neighbour_v)
        accel = (self.consensus(p, v, neighbours)
                 - self.k_g * self.tracking_gradient(p, v, inp.t, (inp.reference_p, inp.reference_v))
                 + avoidance)
        return LawOutput(accel=accel, avoidance_accel=avoidance)

    # --- the ensemble form: R runs at once (uavform.sim.ensemble) --------------------------
    def ensemble(self, inp) -> LawOutput:
        """U (43) of R runs at once from an :class:`~uavform.sim.ensemble.EnsembleLawInput`
        (exact information): :meth:`__call__`'s formulas with a leading run axis, the avoidance
        summed over each UAV's acting pairs in the same order. Arrays (R,n,3)."""
        p, v = inp.p, inp.v
        grad_a = self._ensemble_avoidance(p, v, inp.visible, inp.d_xy, inp.d3, inp.object_p)
        l_p, l_v = self._ensemble_laplacian(p, v)
        accel = np.multiply(-self.k_p, l_p, order="C")
        accel -= np.multiply(self.k_v, l_v, order="C")
        rows = self._ensemble_rows()
        if rows is None:  # (a k_g for which k_g * 0 is not +0)
            grad = self._position_gain * (p - inp.reference_p) + self._velocity_gain * (v - inp.reference_v)
            accel -= self.k_g * np.where(self._reference_rows, grad, 0.0)
        elif rows:  # the rows with access only: the others' consensus - k_g * 0.0 is their consensus
            for part in rows:
                grad = (self._position_gain * (p[:, part] - inp.reference_p[:, part])
                        + self._velocity_gain * (v[:, part] - inp.reference_v[:, part]))
                accel[:, part] -= self.k_g * grad
        if grad_a is None:  # no pair acts: -k_g * 0.0 everywhere, and x + -0.0 is x
            avoidance = np.full(p.shape, -self.k_g * 0.0)
            if rows is None:
                accel += avoidance
        else:
            avoidance = -self.k_g * grad_a
            accel += avoidance
        return LawOutput(accel=accel, avoidance_accel=avoidance)

    def _ensemble_rows(self):
        """The UAV rows with reference access as slices of adjacent rows (an empty list: none),
        or None when k_g * 0.0 is not +0.0 (k_g not finite and positive: every row's tracking
        term is then subtracted, as :meth:`__call__` does)."""
        rows = getattr(self, "_access_slices", False)
        if rows is False:
            rows = None
            if math.isfinite(self.k_g) and self.k_g > 0:
                rows, start = [], None
                mask = self.reference_mask.tolist() + [False]
                for i, access in enumerate(mask):
                    if access and start is None:
                        start = i
                    elif not access and start is not None:
                        rows.append(slice(start, i))
                        start = None
            self._access_slices = rows
        return rows

    def _ensemble_laplacian(self, p, v):
        """L (p - sigma) and L v of R runs, (R,n,3) each (views), as one matrix product of L
        with every run's columns side by side, (n, 2R x 3): each entry the same sum over the
        UAVs as the product run by run, at a fraction of the cost of R products."""
        R, n = p.shape[:2]
        columns = np.empty((n, 2, R, 3))
        np.subtract(p.transpose(1, 0, 2), self.offsets[:, None, :], out=columns[:, 0])
        columns[:, 1] = v.transpose(1, 0, 2)
        product = (self.laplacian @ columns.reshape(n, -1)).reshape(n, 2, R, 3)
        return product[:, 0].transpose(1, 0, 2), product[:, 1].transpose(1, 0, 2)

    def ensemble_avoidance_gradient(self, p, v, visible, d_xy, d3, object_p):
        """dg_a/dv (R,n,3) of R runs: the pairs each UAV acts on and sees, their lines of sight
        from the exact centres ``object_p`` (R,m,3) and the measured lengths (R,n,m)."""
        grad = self._ensemble_avoidance(p, v, visible, d_xy, d3, object_p)
        return np.zeros(p.shape) if grad is None else grad

    def _ensemble_avoidance(self, p, v, visible, d_xy, d3, object_p):
        """:meth:`ensemble_avoidance_gradient`, or None when no pair acts (the gradient is 0)."""
        R, n = p.shape[:2]
        m = visible.shape[2]
        d_all = d3 if self.readings.avoidance_distance == "3d" else d_xy
        # the regions of _acts_on on the whole (R,n,m) arrays first: few pairs are ever in one,
        # and the rest is formed for those only, in the same row-major order
        acting = self.acts & visible
        acting &= d_all <= self.detection_radius
        if self.hold_distance is None:
            acting &= d_all > self.collision_radius
        flat = acting.ravel().nonzero()[0]
        if not len(flat):
            return None
        row, obj = np.divmod(flat, m)
        d = d_all.ravel()[flat]
        # each pair's object centre, UAV position and velocity as rows of the flat (.., 3) arrays
        rel = object_p.reshape(-1, 3).take(row // n * m + obj, axis=0) - p.reshape(-1, 3).take(row, axis=0)
        rel_x, rel_y = rel[:, 0], rel[:, 1]
        vel = v.reshape(-1, 3).take(row, axis=0)
        vx, vy = vel[:, 0], vel[:, 1]
        if self.readings.objects_behind == "ignore":
            ahead = rel_x * vx + rel_y * vy > 0
            if not ahead.any():
                return None
            row, obj, d, rel_x, rel_y, vx, vy = (x[ahead] for x in (row, obj, d, rel_x, rel_y, vx, vy))
            flat = flat[ahead]
        coef, perp_x, perp_y = self._pair_terms(
            elementwise.ARRAY, d, rel_x, rel_y, d_xy.ravel()[flat],
            self.detection_radius[obj], self.collision_radius[obj], self.safe_radius[obj],
            None if self.hold_distance is None else self.hold_distance[obj], vx, vy)
        twice = 2 * coef
        grad = np.zeros((R * n, 3))
        grad[:, 0] = np.bincount(row, twice * perp_x, R * n)
        grad[:, 1] = np.bincount(row, twice * perp_y, R * n)
        return grad.reshape(R, n, 3)


FormationLaw = WangXin2013  # the name the paper's law had before laws were pluggable
