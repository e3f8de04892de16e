"""The compiled kernel of :mod:`uavform.sim.compiled`: numba's, imported only when numba is.

:func:`fly`: one call flies R runs of one shape, run after run, tick after tick, in one
compiled loop: the sight of the objects, the wind, the paper's law (43), the inverse map (6),
the saturation (:func:`guidance`, also called alone for a 6-DOF run's tick:
:func:`guidance_tick`) and the plant (the double integrator, or the point mass (4) by RK4), each written as a loop
over UAVs with the formulas of the numpy ensemble (:mod:`uavform.sim.ensemble`) in their
order, so that the floats are the same up to their last bits: numpy's SIMD arctan2, arcsin
and log10 differ from the C library's (which numba calls) by an ulp or two, and the kernel
takes sqrt(x^2 + y^2) for hypot and the inverse map's cos and sin of the flight angles from
the velocity (within an ulp or two, at a fraction of the calls' cost). What is formed once
per state (the mean wind at the UAVs' altitudes, the angles' trigonometry, a UAV pair's
distances) is reused where numpy forms it again: the same floats.

What the kernel does not decide, the caller does from its outputs: collisions (from the
logged distances and positions, by the collision tracker), the fault messages (from the
state where the plant left its envelope), and a run whose law output is not finite (flown
again alone). ``error_model="numpy"``: a division by zero is inf or NaN, as on arrays (the
envelope test then ends the run), never a Python exception.

What keeps the loop cheap (the floats unchanged, no fastmath): every helper and the guidance
tick are inlined into it by numba (``inline="always"``; an out-of-line call passes each array
as a dozen scalars), and the loop (``_fly``) is compiled without numba's runtime, so that no
array's reference count is touched per tick: :func:`fly` allocates its work arrays.
``python benchmarks/compiled_throughput.py --kernel`` measures its CPU per UAV-tick.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_OPTIONS = {"cache": True, "error_model": "numpy", "nogil": True}
# the per-tick helpers inlined into their callers by numba (an out-of-line call passes every array
# as a dozen scalars and counts its references: ~80 ns per UAV-tick at n = 4; the same floats)
_INLINE = {**_OPTIONS, "inline": "always"}

# the run's fate, one integer per run (the caller's codes: uavform.sim.compiled)
FLEW = 0          # logged every tick of the duration
PLANT_FAULT = 1   # left the envelope while advancing the last tick but one it logged
NOT_FINITE = 2    # the law's output was not finite at the tick after the last logged


@njit(**_INLINE)
def _maximum(a, b):
    """np.maximum of two floats: NaN if either is."""
    if a != a or b != b:
        return math.nan
    return a if a >= b else b


@njit(**_INLINE)
def _minimum(a, b):
    """np.minimum of two floats: NaN if either is."""
    if a != a or b != b:
        return math.nan
    return a if a <= b else b


@njit(**_INLINE)
def _shear(gust_on, shear_gain, shear_base, h, out):
    """The gust's mean wind (n,) at altitudes h: the part of V_w that depends on the state only."""
    if not gust_on:
        out[:] = 0.0
        return
    for i in range(h.shape[0]):
        out[i] = shear_gain * math.log10(_maximum(h[i], 1.0)) + shear_base


@njit(**_INLINE)
def _interval(t, hold):
    """The turbulence's hold interval that contains t."""
    return int(math.floor(t / hold + 1e-9))


@njit(**_INLINE)
def _wind_along(gust_on, hold, direction, turbulence, t, shear, unit, out):
    """V_w (n,) at time t of one run (its turbulence (K,n)), from the mean wind at the UAVs'
    altitudes (:func:`_shear`) and their unit velocities (n,3)."""
    if not gust_on:
        out[:] = 0.0
        return
    k = _interval(t, hold)
    for i in range(shear.shape[0]):
        speed = shear[i] + turbulence[k, i]
        out[i] = speed * ((unit[i, 0] * direction[0] + unit[i, 1] * direction[1]) + unit[i, 2] * direction[2])


@njit(**_INLINE)
def _trigonometry(y, trig, unit):
    """cos gamma, sin gamma, cos chi, sin chi (4,n) of the state rows y (6,n), and the unit
    velocities (n,3) they make, as the ensemble's _unit forms them."""
    for i in range(y.shape[1]):
        cg, sg = math.cos(y[4, i]), math.sin(y[4, i])
        cc, sc = math.cos(y[5, i]), math.sin(y[5, i])
        trig[0, i], trig[1, i], trig[2, i], trig[3, i] = cg, sg, cc, sc
        unit[i, 0] = cg * cc
        unit[i, 1] = cg * sc
        unit[i, 2] = sg


@njit(**_INLINE)
def _derivatives(y, trig, have_trig, wind, n_cos_phi, lateral, c1_n_g2, thrust, c0, g, mass, out):
    """dy/dt (6,n) of the point mass (4) with the tick's held controls; ``trig``: y's
    :func:`_trigonometry` when ``have_trig``."""
    for i in range(y.shape[1]):
        speed = y[3, i]
        if have_trig:
            cg, sg, cc, sc = trig[0, i], trig[1, i], trig[2, i], trig[3, i]
        else:
            cg, sg = math.cos(y[4, i]), math.sin(y[4, i])
            cc, sc = math.cos(y[5, i]), math.sin(y[5, i])
        va = speed - wind[i]
        va2 = va * va
        d = c0 * va2 + c1_n_g2[i] / va2
        vh = speed * cg
        out[0, i] = vh * cc
        out[1, i] = vh * sc
        out[2, i] = speed * sg
        out[3, i] = (thrust[i] - d) / mass - g * sg
        out[4, i] = (g / speed) * (n_cos_phi[i] - cg)
        out[5, i] = lateral[i] / vh


@njit(**_INLINE)
def _outside(y, min_speed, max_gamma):
    """Whether any UAV's state rows (6,n) are outside the point mass's envelope."""
    for i in range(y.shape[1]):
        for a in range(6):
            if not math.isfinite(y[a, i]):
                return True
        if not (y[2, i] > 0.0 and y[3, i] >= min_speed and abs(y[4, i]) < max_gamma):
            return True
    return False


@njit(**_OPTIONS)
def guidance(t, p, v, speed, shear, offsets, laplacian, access, ref_start, ref_velocity, obstacles,
             k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe, sensor, not_self,
             g, mass, c0, c1, limits, gust_on, hold, direction, turb,
             d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd):
    """One guidance tick of one run's n UAVs at time t, from their positions p (n,3),
    velocities v (n,3), speeds |v| (n,) and the gust's mean wind at their altitudes
    (:func:`_shear`): the sight of the objects (m of them: the UAVs, then the obstacles), the
    wind along each velocity, the paper's law (43), the inverse map (6) and the independent
    saturation, with the readings and formulas of :func:`fly` (which calls it every tick).
    Writes the horizontal and 3-D centre distances and the visibility (n,m), the unit
    velocities (n,3), V_w (n,), the law's accel and its avoidance part (n,3), the command
    before and after the limits (3,n: n, phi, T). Returns whether the law's accel is finite."""
    return _guidance(t, p, v, speed, shear,
                     (offsets, laplacian, access, ref_start, ref_velocity, obstacles, k_p, k_v, k_g, position_gain,
                      velocity_gain, acts, detection, collision, safe, sensor, not_self),
                     (g, mass, c0, c1, limits), (gust_on, hold, direction, turb),
                     (d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd))


@njit(**_INLINE)
def _guidance(t, p, v, speed, shear, law, plant, gust, work):
    """:func:`guidance` with its constants and work arrays in four tuples (law, plant, gust,
    work, in :func:`guidance`'s order): a call of fewer than 30 arguments, which numba can
    inline into :func:`fly` (Python passes a longer call's arguments as *args)."""
    (offsets, laplacian, access, ref_start, ref_velocity, obstacles, k_p, k_v, k_g, position_gain, velocity_gain,
     acts, detection, collision, safe, sensor, not_self) = law
    g, mass, c0, c1, limits = plant
    gust_on, hold, direction, turb = gust
    d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd = work
    n, m = p.shape[0], acts.shape[1]
    n_min, n_max, bank_max, t_min, t_max = limits[0], limits[1], limits[2], limits[3], limits[4]
    # --- sight: the lines of sight to every object (the UAVs, then the obstacles); a
    #     UAV pair's lengths once; sqrt(x^2 + y^2) for numpy's hypot (within an ulp, at
    #     a fifth of the libm call's cost)
    for i in range(n):
        for o in range(m):
            if o < i:
                d_xy[i, o], d3[i, o] = d_xy[o, i], d3[o, i]
            elif o == i and math.isfinite(p[i, 0]) and math.isfinite(p[i, 1]) and math.isfinite(p[i, 2]):
                # a UAV to itself: x - x is +0 for a finite x, and so are both roots (a non-finite
                # position's NaNs come from the formula below): 8 of a tick's 28 roots at n = 4
                d_xy[i, o], d3[i, o] = 0.0, 0.0
            else:
                if o < n:
                    rx, ry, rz = p[o, 0] - p[i, 0], p[o, 1] - p[i, 1], p[o, 2] - p[i, 2]
                else:
                    rx = obstacles[o - n, 0] - p[i, 0]
                    ry = obstacles[o - n, 1] - p[i, 1]
                    rz = obstacles[o - n, 2] - p[i, 2]
                dxy = math.sqrt(rx * rx + ry * ry)
                d_xy[i, o] = dxy
                d3[i, o] = math.sqrt(dxy * dxy + rz * rz)
            visible[i, o] = d3[i, o] <= sensor[o] and not_self[i, o]
    # --- the wind along each velocity, as the guidance sees it
    for i in range(n):
        scale = _maximum(speed[i], 1e-9)
        for a in range(3):
            unit[i, a] = v[i, a] / scale
    _wind_along(gust_on, hold, direction, turb, t, shear, unit, wind_g)
    # --- the law (43): consensus, tracking, avoidance summed over the acting pairs
    finite = True
    for i in range(n):
        gx, gy = 0.0, 0.0
        vx, vy = v[i, 0], v[i, 1]
        for o in range(m):
            if not (acts[i, o] and visible[i, o]):
                continue
            d = d3[i, o]
            if not (d <= detection[o] and d > collision[o]):
                continue
            if o < n:
                rx, ry = p[o, 0] - p[i, 0], p[o, 1] - p[i, 1]
            else:
                rx, ry = obstacles[o - n, 0] - p[i, 0], obstacles[o - n, 1] - p[i, 1]
            d2 = d * d
            a_ = detection[o] * detection[o] - d2
            b_ = d2 - collision[o] * collision[o]
            coef = (a_ * a_) / (b_ * b_)
            dxy = d_xy[i, o]
            above = dxy == 0
            d_safe = 1.0 if above else dxy
            ux = 1.0 if above else rx / d_safe
            uy = ry / d_safe
            sin_d = 1.0 if above else _minimum(safe[o] / d_safe, 1.0)
            cos_d = math.sqrt(1.0 - sin_d * sin_d)
            sin_s = 1.0 * sin_d  # tangent_side literal: the side is +1
            ex = ux * cos_d + sin_s * uy
            ey = uy * cos_d - sin_s * ux
            along = ex * vx + ey * vy
            twice = 2 * coef
            gx += twice * (vx - along * ex)
            gy += twice * (vy - along * ey)
        avoid_x, avoid_y, avoid_z = -k_g * gx, -k_g * gy, -k_g * 0.0
        avoid[i, 0], avoid[i, 1], avoid[i, 2] = avoid_x, avoid_y, avoid_z
        for a in range(3):
            lp, lv = 0.0, 0.0
            for j in range(n):
                lp += laplacian[i, j] * (p[j, a] - offsets[j, a])
                lv += laplacian[i, j] * v[j, a]
            consensus = -k_p * lp - k_v * lv
            if access[i]:
                tracking = (position_gain * (p[i, a] - (ref_start[a] + ref_velocity[a] * t))
                            + velocity_gain * (v[i, a] - ref_velocity[a]))
            else:
                tracking = 0.0
            part = avoid_x if a == 0 else (avoid_y if a == 1 else avoid_z)
            accel[i, a] = consensus - k_g * tracking + part
            if not math.isfinite(accel[i, a]):
                finite = False
    # --- the inverse map (6) (bank_branch atan, the true airspeed, the raw load's drag)
    #     and the independent saturation
    for i in range(n):
        # cos and sin of chi = atan2(vy, vx) and gamma = asin(vz / V) from the velocity
        # itself (the same values within an ulp or two, without four libm calls)
        if speed[i] >= 1e-3:
            vh = math.sqrt(v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1])
            cc, sc = (v[i, 0] / vh, v[i, 1] / vh) if vh > 0 else (1.0, 0.0)
            sg = _minimum(_maximum(v[i, 2] / speed[i], -1.0), 1.0)
            cg = math.sqrt(1.0 - sg * sg)
        else:
            cc, sc, cg, sg = 1.0, 0.0, 1.0, 0.0
        ax, ay, ah = accel[i, 0], accel[i, 1], accel[i, 2]
        along_h = ax * cc + ay * sc
        lateral = ay * cc - ax * sc
        lift = ah + g
        vertical = cg * lift - sg * along_h
        sign = 1.0 if vertical >= 0.0 else -1.0
        phi_raw = math.atan2(lateral * sign, abs(vertical))
        hyp = math.sqrt(lateral * lateral + vertical * vertical)
        n_raw = sign * hyp / g
        airspeed = speed[i] - wind_g[i]
        va2 = airspeed * airspeed
        drag = c0 * va2 + c1 * (n_raw * n_raw) / va2 if va2 > 0 else c0 * va2 + math.inf
        thrust_raw = (sg * lift + cg * along_h) * mass + drag
        n_c = _minimum(_maximum(n_raw, n_min), n_max)
        phi_c = _minimum(_maximum(phi_raw, -bank_max), bank_max)
        t_c = _minimum(_maximum(thrust_raw, t_min), t_max)
        raw[0, i], raw[1, i], raw[2, i] = n_raw, phi_raw, thrust_raw
        cmd[0, i], cmd[1, i], cmd[2, i] = n_c, phi_c, t_c
    return finite


@njit(**_OPTIONS)
def guidance_tick(t, p, v, speed, offsets, laplacian, access, ref_start, ref_velocity, obstacles,
                  k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe, sensor, not_self,
                  g, mass, c0, c1, limits, gust_on, shear_gain, shear_base, hold, direction, turb,
                  altitude, shear, d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd, saturated):
    """:func:`guidance` of one run at any level (the 6-DOF's), the gust's mean wind formed
    from the altitudes of p as :func:`fly` forms it at the double integrator (``altitude``,
    ``shear``: (n,) work arrays), and the saturation flags (n,3) of n, phi and T."""
    n = p.shape[0]
    for i in range(n):
        altitude[i] = p[i, 2]
    _shear(gust_on, shear_gain, shear_base, altitude, shear)
    finite = guidance(t, p, v, speed, shear, offsets, laplacian, access, ref_start, ref_velocity, obstacles,
                      k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe, sensor, not_self,
                      g, mass, c0, c1, limits, gust_on, hold, direction, turb,
                      d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd)
    for i in range(n):
        for a in range(3):
            saturated[i, a] = cmd[a, i] != raw[a, i]
    return finite


def _flat(history: np.ndarray, runs: int) -> np.ndarray:
    """A history (R,T,...) as an (R, T x row width) view of it (an empty one: (R, 0), never
    written); a copy would take the kernel's writes, so a non-contiguous one is refused."""
    if history.size == 0:
        return np.empty((runs, 0), dtype=history.dtype)
    if not history.flags.c_contiguous:
        raise ValueError(f"a history of shape {history.shape} is not C-contiguous: the kernel writes it in place")
    return history.reshape(runs, -1)


def fly(point_mass, dt, n_ticks, n_steps, h_step, min_speed, max_gamma,
        offsets, laplacian, access, ref_start, ref_velocity, obstacles,
        k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe, sensor, not_self,
        g, mass, c0, c1, limits,
        gust_on, shear_gain, shear_base, hold, direction, turbulence,
        p0, v0, y0,
        h_t, h_p, h_v, h_speed, h_gamma, h_chi, h_accel, h_avoid, h_n_raw, h_phi_raw, h_thrust_raw,
        h_n, h_phi, h_thrust, h_saturated, h_wind, h_distance, h_detection, h_airspeed, h_wind_state,
        logged, fate, fault_time, fault_y):
    """Fly R runs (module docstring). Shared: the timing, the law's constants, the inverse
    map's and the limits (n_min, n_max, bank_max, T_min, T_max), the gust's; per run: the
    initial positions p0 (R,n,3), velocities v0 (R,n,3) (double integrator) or state rows y0
    (R,6,n) (point mass) and turbulence (R,K,n). Writes each run's history rows (R,T,...),
    ``logged`` (ticks), ``fate`` (FLEW, PLANT_FAULT, NOT_FINITE), the fault's time and, at
    the point mass, the state rows (6,n) where the plant left its envelope."""
    # the work arrays allocated here, so that the compiled loop (_fly) runs without numba's
    # reference counting: inlined into the loop, every helper's array arguments were counted
    # in and out at each call, ~30% of the flight's time
    n = p0.shape[1]
    m = acts.shape[1]
    p = np.empty((n, 3))
    v = np.empty((n, 3))
    y = np.empty((6, n))
    unit = np.empty((n, 3))
    speed = np.empty(n)
    chi = np.empty(n)
    gamma = np.empty(n)
    wind_g = np.empty(n)
    wind_state = np.empty(n)
    d_xy = np.empty((n, m))
    d3 = np.empty((n, m))
    visible = np.zeros((n, m), dtype=np.bool_)
    accel = np.empty((n, 3))
    avoid = np.empty((n, 3))
    raw = np.empty((3, n))
    cmd = np.empty((3, n))
    n_cmd = np.empty(n)
    phi_cmd = np.empty(n)
    t_cmd = np.empty(n)
    n_cos_phi = np.empty(n)
    lateral_c = np.empty(n)
    c1_n_g2 = np.empty(n)
    k1 = np.empty((6, n))
    k2 = np.empty((6, n))
    k3 = np.empty((6, n))
    k4 = np.empty((6, n))
    stage = np.empty((6, n))
    # of the current state: the mean wind at the UAVs' altitudes and, at the point mass, the
    # trigonometry and unit velocities of its angles (the next step's start reuses them)
    shear_s = np.empty(n)
    trig_s = np.empty((4, n))
    unit_s = np.empty((n, 3))
    altitude = np.empty(n)
    # each history (R,T,...) as (R, T x its row's width): a tick's entries at one offset per width
    # (k n + i, times 1, 3 or m) instead of four indices each, ~5% of the flight at the point mass
    R = p0.shape[0]
    (h_p, h_v, h_speed, h_gamma, h_chi, h_accel, h_avoid, h_n_raw, h_phi_raw, h_thrust_raw, h_n, h_phi, h_thrust,
     h_saturated, h_wind, h_distance, h_detection, h_airspeed, h_wind_state) = [
        _flat(h, R) for h in (h_p, h_v, h_speed, h_gamma, h_chi, h_accel, h_avoid, h_n_raw, h_phi_raw, h_thrust_raw,
                              h_n, h_phi, h_thrust, h_saturated, h_wind, h_distance, h_detection, h_airspeed,
                              h_wind_state)]
    _fly(point_mass, dt, n_ticks, n_steps, h_step, min_speed, max_gamma, offsets, laplacian, access, ref_start,
         ref_velocity, obstacles, k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe,
         sensor, not_self, g, mass, c0, c1, limits, gust_on, shear_gain, shear_base, hold, direction, turbulence,
         p0, v0, y0, h_t, h_p, h_v, h_speed, h_gamma, h_chi, h_accel, h_avoid, h_n_raw, h_phi_raw, h_thrust_raw,
         h_n, h_phi, h_thrust, h_saturated, h_wind, h_distance, h_detection, h_airspeed, h_wind_state, logged,
         fate, fault_time, fault_y,
         (p, v, y, unit, speed, chi, gamma, wind_g, wind_state, d_xy, d3, visible, accel, avoid, raw, cmd, n_cmd,
         phi_cmd, t_cmd, n_cos_phi, lateral_c, c1_n_g2, k1, k2, k3, k4, stage, shear_s, trig_s, unit_s, altitude))


@njit(**_OPTIONS, _nrt=False)  # no allocation inside: its arrays are the caller's
def _fly(point_mass, dt, n_ticks, n_steps, h_step, min_speed, max_gamma,
         offsets, laplacian, access, ref_start, ref_velocity, obstacles,
         k_p, k_v, k_g, position_gain, velocity_gain, acts, detection, collision, safe, sensor, not_self,
         g, mass, c0, c1, limits,
         gust_on, shear_gain, shear_base, hold, direction, turbulence,
         p0, v0, y0,
         h_t, h_p, h_v, h_speed, h_gamma, h_chi, h_accel, h_avoid, h_n_raw, h_phi_raw, h_thrust_raw,
         h_n, h_phi, h_thrust, h_saturated, h_wind, h_distance, h_detection, h_airspeed, h_wind_state,
         logged, fate, fault_time, fault_y, scratch):
    """:func:`fly`'s loop, its work arrays (``scratch``, in :func:`fly`'s order) given."""
    R, n = p0.shape[0], p0.shape[1]
    m = acts.shape[1]
    (p, v, y, unit, speed, chi, gamma, wind_g, wind_state, d_xy, d3, visible, accel, avoid, raw, cmd, n_cmd,
     phi_cmd, t_cmd, n_cos_phi, lateral_c, c1_n_g2, k1, k2, k3, k4, stage, shear_s, trig_s, unit_s, altitude) = scratch
    half, sixth = h_step / 2, h_step / 6
    law_c = (offsets, laplacian, access, ref_start, ref_velocity, obstacles, k_p, k_v, k_g, position_gain,
             velocity_gain, acts, detection, collision, safe, sensor, not_self)
    plant_c = (g, mass, c0, c1, limits)
    work = (d_xy, d3, visible, unit, wind_g, accel, avoid, raw, cmd)
    wind_interval = -1  # the hold interval of wind_state's time
    for r in range(R):
        turb = turbulence[r]
        if point_mass:
            for a in range(6):  # (element by element: an array's assignment needs numba's runtime)
                for i in range(n):
                    y[a, i] = y0[r, a, i]
            _trigonometry(y, trig_s, unit_s)
            _shear(gust_on, shear_gain, shear_base, y[2], shear_s)
            for i in range(n):
                p[i, 0], p[i, 1], p[i, 2] = y[0, i], y[1, i], y[2, i]
                for a in range(3):
                    v[i, a] = y[3, i] * unit_s[i, a]
            _wind_along(gust_on, hold, direction, turb, 0.0, shear_s, unit_s, wind_state)
            wind_interval = _interval(0.0, hold)
        else:
            for i in range(n):
                for a in range(3):
                    p[i, a], v[i, a] = p0[r, i, a], v0[r, i, a]
        faulted = False
        fate[r] = FLEW
        for k in range(n_ticks):
            t = fault_time[r] if faulted else k * dt
            # --- the flight angles (7) of the state's velocities
            for i in range(n):
                s = math.sqrt((v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]) + v[i, 2] * v[i, 2])
                speed[i] = s
                if s >= 1e-3:  # MIN_SPEED_FOR_ANGLES
                    chi[i] = math.atan2(v[i, 1], v[i, 0])
                    sin_gamma = v[i, 2] / s
                else:
                    chi[i] = 0.0
                    sin_gamma = 0.0
                gamma[i] = math.asin(_minimum(_maximum(sin_gamma, -1.0), 1.0))
            if not point_mass:  # (the point mass's state has it: its altitudes are p's)
                for i in range(n):
                    altitude[i] = p[i, 2]
                _shear(gust_on, shear_gain, shear_base, altitude, shear_s)
            finite = _guidance(t, p, v, speed, shear_s, law_c, plant_c, (gust_on, hold, direction, turb), work)
            if not finite and not faulted:  # the single-run path decides this run's outcome
                fate[r] = NOT_FINITE
                logged[r] = k
                break
            # --- log the tick
            for i in range(n):
                n_raw, phi_raw, thrust_raw = raw[0, i], raw[1, i], raw[2, i]
                n_c, phi_c, t_c = cmd[0, i], cmd[1, i], cmd[2, i]
                n_cmd[i], phi_cmd[i], t_cmd[i] = n_c, phi_c, t_c
                row = k * n + i  # the history rows' offset (fly's flat histories)
                row3, row_m = row * 3, row * m
                for a in range(3):
                    h_avoid[r, row3 + a] = avoid[i, a]
                h_n_raw[r, row], h_phi_raw[r, row], h_thrust_raw[r, row] = n_raw, phi_raw, thrust_raw
                h_n[r, row], h_phi[r, row], h_thrust[r, row] = n_c, phi_c, t_c
                h_saturated[r, row3] = n_c != n_raw
                h_saturated[r, row3 + 1] = phi_c != phi_raw
                h_saturated[r, row3 + 2] = t_c != thrust_raw
                h_speed[r, row], h_gamma[r, row], h_chi[r, row] = speed[i], gamma[i], chi[i]
                h_wind[r, row] = wind_g[i]
                for a in range(3):
                    h_p[r, row3 + a] = p[i, a]
                    h_v[r, row3 + a] = v[i, a]
                    h_accel[r, row3 + a] = accel[i, a]
                for o in range(m):
                    h_distance[r, row_m + o] = d3[i, o]
                    h_detection[r, row_m + o] = visible[i, o]
                if point_mass:
                    h_airspeed[r, row] = y[3, i] - wind_state[i]
                    h_wind_state[r, row] = wind_state[i]
            h_t[r, k] = t
            if faulted or k == n_ticks - 1:
                logged[r] = k + 1
                break
            # --- advance the plant over the tick
            tk = k * dt
            if point_mass:
                for i in range(n):
                    phi_i = phi_cmd[i]  # (one load: its cos and sin then one sincos call)
                    n_cos_phi[i] = n_cmd[i] * math.cos(phi_i)
                    lateral_c[i] = g * n_cmd[i] * math.sin(phi_i)
                    c1_n_g2[i] = c1 * (n_cmd[i] * n_cmd[i])
                for step in range(n_steps):
                    # the wind sampled once per step (at its start) and held over its stages;
                    # at a tick's first step the state's, sampled at the tick's end before
                    if not (step == 0 and _interval(tk, hold) == wind_interval):
                        _wind_along(gust_on, hold, direction, turb, tk, shear_s, unit_s, wind_state)
                    _derivatives(y, trig_s, True, wind_state, n_cos_phi, lateral_c, c1_n_g2, t_cmd, c0, g, mass, k1)
                    for a in range(6):
                        for i in range(n):
                            stage[a, i] = k1[a, i] * half + y[a, i]
                    _derivatives(stage, trig_s, False, wind_state, n_cos_phi, lateral_c, c1_n_g2, t_cmd, c0, g, mass,
                                 k2)
                    for a in range(6):
                        for i in range(n):
                            stage[a, i] = k2[a, i] * half + y[a, i]
                    _derivatives(stage, trig_s, False, wind_state, n_cos_phi, lateral_c, c1_n_g2, t_cmd, c0, g, mass,
                                 k3)
                    for a in range(6):
                        for i in range(n):
                            stage[a, i] = k3[a, i] * h_step + y[a, i]
                    _derivatives(stage, trig_s, False, wind_state, n_cos_phi, lateral_c, c1_n_g2, t_cmd, c0, g, mass,
                                 k4)
                    for a in range(6):
                        for i in range(n):
                            y[a, i] = y[a, i] + (((k1[a, i] + 2 * k2[a, i]) + 2 * k3[a, i]) + k4[a, i]) * sixth
                    tk += h_step
                    _trigonometry(y, trig_s, unit_s)
                    _shear(gust_on, shear_gain, shear_base, y[2], shear_s)
                    if _outside(y, min_speed, max_gamma):  # the run stops where it left the envelope
                        faulted = True
                        fate[r] = PLANT_FAULT
                        fault_time[r] = tk
                        for a in range(6):
                            for i in range(n):
                                fault_y[r, a, i] = y[a, i]
                        break
                t_end = fault_time[r] if faulted else tk
                _wind_along(gust_on, hold, direction, turb, t_end, shear_s, unit_s, wind_state)
                wind_interval = _interval(t_end, hold)
                for i in range(n):
                    p[i, 0], p[i, 1], p[i, 2] = y[0, i], y[1, i], y[2, i]
                    for a in range(3):
                        v[i, a] = y[3, i] * unit_s[i, a]
            else:
                ok = True
                for i in range(n):
                    for a in range(3):
                        p[i, a] = p[i, a] + v[i, a] * dt + 0.5 * accel[i, a] * dt * dt
                        v[i, a] = v[i, a] + accel[i, a] * dt
                        if not (math.isfinite(p[i, a]) and math.isfinite(v[i, a])):
                            ok = False
                    if not p[i, 2] > 0.0:
                        ok = False
                if not ok:
                    faulted = True
                    fate[r] = PLANT_FAULT
                    fault_time[r] = tk + dt
