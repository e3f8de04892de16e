"""The numbers of ``reports/findings.md`` that come from run histories rather than from the
metrics of the kept reports, re-derived by flying the runs.

    python reports/findings_facts.py            # every fact
    python reports/findings_facts.py side_b     # one or more facts by name

Each fact flies the shipped scenarios with the library (the code ``uavform run`` uses, the
scenario's seed) and prints its numbers as findings.md quotes them. The whole set takes a
few seconds per fact on one core; ``bias_sum`` draws the sensing study's biases without
flying. The numbers that findings.md takes from the kept reports' metrics are checked
against those files by ``tests/test_claims.py`` instead.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np

from uavform import load_scenario, simulate
from uavform.guidance.inverse_map import drag
from uavform.guidance.sensing import autopilot_sensor_noise

ROOT = Path(__file__).resolve().parents[1]
READINGS = [(side, behind) for side in ("literal", "mirrored") for behind in ("act", "ignore")]
SHORT = {"double-integrator": "DI", "point-mass": "PM", "jsbsim": "6-DOF"}


def scenario(name: str, **changes):
    sc = load_scenario(ROOT / "scenarios" / f"{name}.yaml")
    return sc.with_changes(**changes) if changes else sc


def first(mask) -> int:
    hits = np.flatnonzero(mask)
    return int(hits[0]) if len(hits) else -1


def side_b() -> None:
    """Which side of obstacle 1 UAV 3 takes on paper_b, per level and reading."""
    for level in ("double-integrator", "point-mass", "jsbsim"):
        for side, behind in READINGS:
            sc = scenario("paper_b", readings={"tangent_side": side, "objects_behind": behind})
            run = simulate(sc, level)
            h, i, k_obs = run.history, 2, sc.n_uav  # UAV 3; obstacle 1 is the first object after the UAVs
            centre_y = sc.obstacles[0].center_m[1]
            k0 = first(h["in_detection"][:, i, k_obs])
            offset = centre_y - h["p"][k0, i, 1]  # > 0: the obstacle is on UAV 3's +y side
            push = h["accel_avoid"][k0 + 1, i, 1]  # the first tick the avoidance term acts
            text = (f"{SHORT[level]:5s} {side:8s} {behind:6s}: at detection ({h['t'][k0]:.2f} s) obstacle 1 is "
                    f"{abs(offset):.2f} m on UAV 3's {'+y' if offset > 0 else '-y'} side, the avoidance term "
                    f"pushes toward {'+y' if push > 0 else '-y'}; ")
            if run.status == "collision":
                text += f"collision at {run.end_time_s:.2f} s"
            else:
                k = int(np.argmin(h["distance"][:, i, k_obs]))
                passed = h["p"][k, i, 1] - centre_y
                text += (f"UAV 3 passes on the obstacle's {'+y' if passed > 0 else '-y'} side "
                         f"({abs(passed):.1f} m across the track at {h['t'][k]:.2f} s)")
            print(text)


def braking_b() -> None:
    """The double integrator's braking and the point mass's lost braking on paper_b."""
    sc = scenario("paper_b")
    run = simulate(sc, "double-integrator")
    h, i = run.history, 2
    t, speed = h["t"], h["V"][:, i]
    decel = -np.diff(speed) / np.diff(t)
    k0 = first(h["in_detection"][:, i, sc.n_uav])
    k28 = first(t >= 28.0)
    kmin = int(np.argmin(speed))
    print(f"DI: UAV 3 decelerates at up to {decel.max():.1f} m/s2 ({decel.max() / 9.81:.2f} g); "
          f"{speed[k0]:.2f} m/s at detection ({t[k0]:.2f} s), {speed[k28]:.2f} m/s at {t[k28]:.2f} s, "
          f"min {speed[kmin]:.2f} m/s at {t[kmin]:.2f} s")
    print("DI: min speeds per UAV " + ", ".join(f"{v:.2f}" for v in np.nanmin(h["V"], axis=0)) + " m/s")
    p_ref = np.array(sc.reference.start_m) + np.array(sc.reference.velocity_mps) * t[-1]
    print(f"DI: UAV 1 minus reference at {t[-1]:.0f} s: x {h['p'][-1, 0, 0] - p_ref[0]:+.1f} m")
    run = simulate(sc, "point-mass")
    h = run.history
    t, speed = h["t"], h["V"][:, i]
    k0 = first(h["in_detection"][:, i, sc.n_uav])
    k_clip = k0 + first(h["thrust_raw"][k0:, i] < 0)
    k_low = k_clip + int(np.argmin(speed[k_clip:]))
    for when in (26.65, 27.25):
        k = int(np.argmin(np.abs(t - when)))
        print(f"PM: UAV 3 raw thrust {h['thrust_raw'][k, i]:.0f} N at {t[k]:.2f} s")
    params = sc.airframe.constants()
    for n_g in (1.0, 2.0):
        print(f"(66): drag deceleration at 57 m/s, n = {n_g:g}: "
              f"{float(drag(np.array([57.0]), np.array([n_g]), params)[0]) / params.mass_kg:.2f} m/s2")
    print(f"PM: UAV 3 speed {speed[k_clip]:.2f} m/s at {t[k_clip]:.2f} s (first raw T < 0), "
          f"min {speed[k_low]:.2f} m/s at {t[k_low]:.2f} s; mean deceleration "
          f"{(speed[k_clip] - speed[k_low]) / (t[k_low] - t[k_clip]):.2f} m/s2")


def warning_b() -> None:
    """How much warning UAV 3 gets on paper_b at the point mass (default readings)."""
    sc = scenario("paper_b")
    run = simulate(sc, "point-mass")
    h, i = run.history, 2
    t, d = h["t"], h["distance"][:, i, sc.n_uav]
    big, small = sc.radii.detection_m + 15.0, sc.radii.uav_m + 15.0
    coef = np.where(d <= big, (big**2 - d**2) ** 2 / (d**2 - small**2) ** 2, 0.0)
    for level_of_coef in (0.1, 2.5):  # where the coefficient reaches a value: d^2 = (B^2 + s S^2) / (1 + s)
        root = np.sqrt(level_of_coef)
        d_at = np.sqrt((big**2 + root * small**2) / (1 + root))
        k = first(coef >= level_of_coef)
        print(f"coefficient {level_of_coef} at d = {d_at:.1f} m; PM: first tick at or above it {t[k]:.2f} s "
              f"(d = {d[k]:.1f} m, raw n {h['n_g_raw'][k, i]:.2f} g)")
    ks = first(h["saturated"][:, i, 0])
    y0, y1 = h["p"][ks, i, 1], h["p"][-1, i, 1]
    print(f"PM: n first saturated at {t[ks]:.2f} s, d = {d[ks]:.1f} m, {run.end_time_s - t[ks]:.2f} s before the "
          f"collision; UAV 3 y {y0:.2f} -> {y1:.2f} m ({y1 - y0:+.1f} m); "
          f"a horizontal pass needs y < {sc.obstacles[0].center_m[1] - small:.1f} m")
    print(f"PM: lateral offset of obstacle 1 at detection "
          f"{sc.obstacles[0].center_m[1] - h['p'][first(h['in_detection'][:, i, sc.n_uav]), i, 1]:.2f} m")


def sink_b() -> None:
    """How low, and when, the point mass flies on paper_b under the ignore reading at 20 Hz."""
    # the other guidance rates: scenarios/studies/convergence_paper_b.yaml
    for side in ("literal", "mirrored"):
        sc = scenario("paper_b", readings={"tangent_side": side, "objects_behind": "ignore"})
        run = simulate(sc, "point-mass")
        low = run.history["p"][:, :, 2]
        k, j = np.unravel_index(np.argmin(low), low.shape)
        print(f"PM {side:8s} ignore: {run.status} at {run.end_time_s:.2f} s; lowest {low[k, j]:.2f} m "
              f"(UAV {sc.uavs[j].id}) at {run.history['t'][k]:.2f} s")


def dive_grid16() -> None:
    """The push-over of UAV 2 at the point mass on grid16_obstacles."""
    sc = scenario("grid16_obstacles")
    run = simulate(sc, "point-mass")
    h = run.history
    i = [u.id for u in sc.uavs].index(2)
    t = h["t"]
    k = first(h["n_g_raw"][:, i] < sc.limits.n_g_min)
    g = h["gamma"][:, i]
    print(f"PM: UAV 2 raw n first below {sc.limits.n_g_min} g at {t[k]:.2f} s: {h['n_g_raw'][k, i]:.0f} g at gamma "
          f"{np.degrees(g[k]):.1f} deg for a commanded a = ({h['accel_cmd'][k, i, 0]:.0f}, "
          f"{h['accel_cmd'][k, i, 1]:.0f}, {h['accel_cmd'][k, i, 2]:.1f}) m/s2 [x, y, h], "
          f"flown as {h['n_g'][k, i]:.1f} g at bank {np.degrees(h['phi'][k, i]):.0f} deg")
    pushed = h["saturated"][:, i, 0] & (h["n_g"][:, i] < 0)
    print(f"PM: UAV 2 flies n = {sc.limits.n_g_min} g for {pushed.sum() / sc.timing.guidance_rate_hz:.2f} s "
          f"({t[first(pushed)]:.2f} to {t[np.flatnonzero(pushed)[-1]]:.2f} s); steepest gamma "
          f"{np.degrees(g.min()):.1f} deg at {t[np.argmin(g)]:.2f} s; {run.status} at {run.end_time_s:.2f} s; "
          f"obstacle 1 clearance {run.metrics['obstacle_distances_m'][0]['clearance_m']:.2f} m")


def _flat(value, prefix=""):
    if isinstance(value, dict):
        return {k: v for key, item in value.items() for k, v in _flat(item, f"{prefix}{key}.").items()}
    if isinstance(value, list):
        return {k: v for n, item in enumerate(value) for k, v in _flat(item, f"{prefix}{n}.").items()}
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return {prefix.rstrip("."): float(value)}
    return {}


def rk4_step() -> None:
    """The point mass's RK4 step 0.05 s (the shipped scenarios) against 0.01 s."""
    for name in ("paper_a", "paper_b", "paper_b_ignore_behind"):
        metrics = [_flat(simulate(scenario(name, timing={"integration_step_s": step}), "point-mass").metrics)
                   for step in (0.05, 0.01)]
        diffs = {k: abs(metrics[0][k] - metrics[1][k]) for k in metrics[0]
                 if k in metrics[1] and not k.startswith(("wall", "timing", "seed", "duration"))}
        distances = {k: v for k, v in diffs.items() if k.endswith("_m") or "_m." in k}
        key = max(distances, key=distances.get)
        print(f"PM {name}: largest change of a distance metric {distances[key]:.1e} m ({key}); "
              f"of any metric {max(diffs.values()):.1e}")


def drag_rho() -> None:
    """The drag (66) the inverse map predicts against the drag in the 6-DOF airframe's air."""
    sc = scenario("paper_a")
    paper = sc.airframe.constants()
    isa = dataclasses.replace(paper, rho_kgm3=load_scenario(ROOT / "scenarios" / "paper_a_rho80.yaml").airframe.rho_kgm3)
    predicted, actual = (float(drag(np.array([60.0]), np.array([1.0]), c)[0]) for c in (paper, isa))
    stiffness = 2 * sc.weights.w_tp * sc.weights.w_tv / (2 * sc.weights.w_c**2)
    print(f"drag at 60 m/s, n = 1: {predicted:.2f} N with rho {paper.rho_kgm3} against {actual:.2f} N with rho "
          f"{isa.rho_kgm3}: {predicted - actual:.2f} N ({100 * (predicted / actual - 1):.2f} %); "
          f"{sc.n_uav} x that / {paper.mass_kg:g} kg / {stiffness:.3f} 1/s2 = "
          f"{sc.n_uav * (predicted - actual) / paper.mass_kg / stiffness:.1f} m")


def no_gust_a() -> None:
    """paper_a's tracking error with the gust switched off."""
    for level in ("point-mass", "jsbsim"):
        m = simulate(scenario("paper_a", gust={"enabled": False}), level).metrics
        print(f"{SHORT[level]} paper_a without gust: tracking error at 100 s {m['tracking_error_final_m']:.2f} m")


def thrust_a() -> None:
    """Where the law asks for more thrust than the limits allow on paper_a."""
    sc = scenario("paper_a")
    for level in ("double-integrator", "point-mass", "jsbsim"):
        h = simulate(sc, level).history
        raw, t = h["thrust_raw"], h["t"]
        parts = []
        for i, uav in enumerate(sc.uavs):
            high, low = raw[:, i] > sc.limits.thrust_max_n, raw[:, i] < sc.limits.thrust_min_n
            clipped = high | low
            if clipped.any():
                parts.append(f"UAV {uav.id}: {'125 N' if high.any() else ''}{' and ' if high.any() and low.any() else ''}"
                             f"{'0 N' if low.any() else ''} until {t[np.flatnonzero(clipped)[-1]]:.2f} s, raw "
                             f"{raw[:, i].min():.0f} .. {raw[:, i].max():.0f} N")
        print(f"{SHORT[level]}: " + "; ".join(parts))


def bias_sum() -> None:
    """The summed AHRS roll bias per seed of sensing_sweep_paper_a, and the offset it predicts."""
    sc = scenario("paper_a", sensing={"enabled": True})
    stiffness = 2 * sc.weights.w_tp * sc.weights.w_tv / (2 * sc.weights.w_c**2)
    for sigma in (1.0, 3.0):
        for seed in (1, 2, 3):
            cfg = sc.sensing.model_copy(update={"attitude_bias_sigma_deg": sigma})
            bias = np.array([s.phi_bias_rad for s in autopilot_sensor_noise(cfg, sc.n_uav, seed)])
            offset = sc.airframe.g_mps2 * abs(np.tan(bias).sum()) / stiffness
            print(f"sigma {sigma:.0f} deg, seed {seed}: summed roll bias {np.degrees(bias.sum()):+.2f} deg, "
                  f"predicted offset {offset:.0f} m (stiffness {stiffness:.3f} 1/s2)")


def _faulted(events, law_params=None, **changes):
    sc = scenario("paper_a", **changes)
    data = sc.to_dict()
    data["faults"] = {"events": events}
    if law_params:
        data["law"] = {"name": "wang_xin_2013", "params": law_params}
    from uavform.config.scenario import scenario_from_dict
    return scenario_from_dict(data, "paper_a with faults")


def glide_a() -> None:
    """The glide of UAV 1 lost at 30 s on paper_a (still air) against the polar's best glide."""
    from uavform.sim.faults import best_glide
    sc = _faulted([{"at_s": 30.0, "uav": 1, "kind": "uav_lost"}], {"drop_silent_after_s": 1.0},
                  gust={"enabled": False})
    glide = best_glide(sc)
    print(f"polar: (L/D)max = {glide['lift_to_drag']:.2f} at C_L = {glide['cl']:.3f}, "
          f"V = {glide['speed_mps']:.2f} m/s, sink {glide['sink_mps']:.3f} m/s, "
          f"glide angle {glide['glide_angle_deg']:.2f} deg")
    for level in ("point-mass", "jsbsim"):
        r = simulate(sc, level)
        t, h, v = r.history["t"], r.history["p"][:, 0, 2], r.history["V"][:, 0]
        window = (t >= 60.0) & (t <= 80.0) & (h > 1.0)
        sink = -np.polyfit(t[window], h[window], 1)[0]
        speed = v[window].mean()
        # the speed still being traded for height: its energy as an equivalent sink rate
        total = sink - speed * np.polyfit(t[window], v[window], 1)[0] / sc.airframe.g_mps2
        ends = r.metrics["faults"]["failed_uav_ends"]
        end = f"{ends[0]['status']} at {ends[0]['time_s']:.2f} s" if ends else "in the air at the end"
        print(f"{SHORT[level]}: 60-80 s mean speed {speed:.2f} m/s, sink {sink:.3f} m/s (energy sink "
              f"{total:.3f} m/s), glide ratio {np.sqrt(max(speed**2 - sink**2, 0.0)) / sink:.2f} "
              f"(energy {speed / total:.2f}); UAV 1 {end}; run {r.status}")


def motor_a() -> None:
    """Motor failure of UAV 2 at 30 s on paper_a: the failed UAV's deceleration and the others'."""
    from uavform.guidance.inverse_map import drag as drag_n
    sc = _faulted([{"at_s": 30.0, "uav": 2, "kind": "motor_failure"}])
    for level in ("point-mass", "jsbsim"):
        r = simulate(sc, level)
        t, speed, h = r.history["t"], r.history["V"], r.history["p"][:, :, 2]
        k30, k40 = first(t >= 30.0), first(t >= 40.0)
        decel = (speed[k30, 1] - speed[k40, 1]) / (t[k40] - t[k30])
        # what drag alone gives at the mean speed of the window, level flight at 1 g
        v_mid = 0.5 * (speed[k30, 1] + speed[k40, 1])
        d_mid = float(drag_n(np.array([v_mid]), np.array([1.0]), sc.airframe.constants())[0])
        climb = (h[k40, 1] - h[k30, 1]) / (t[k40] - t[k30])
        print(f"{SHORT[level]}: UAV 2 30-40 s: {speed[k30, 1]:.1f} -> {speed[k40, 1]:.1f} m/s "
              f"({decel:.2f} m/s2; drag alone at {v_mid:.1f} m/s, 1 g: {d_mid / sc.airframe.mass_kg:.2f} m/s2; "
              f"climb {climb:+.2f} m/s); the others at 40 s: "
              + ", ".join(f"{x:.1f}" for x in speed[k40, [0, 2, 3]]) + " m/s; "
              f"run {r.status} at {r.metrics['end_time_s']:.2f} s ({r.status_reason})")


def motor_sink_a() -> None:
    """Motor failures at 30 s on paper_a, 6-DOF: the UAVs' lowest speeds, alpha, sink and end.

    The stall protection clips the load-factor command; where it binds the achieved load
    factor falls short of the command, which is the sign printed."""
    from uavform.plants.jsbsim.airframe import airframe_folder
    from uavform.plants.jsbsim.params import PARAMETER_FILE, load_params
    for uav in (1, 2, 3, 4):
        sc = _faulted([{"at_s": 30.0, "uav": uav, "kind": "motor_failure"}])
        r = simulate(sc, "jsbsim")
        peak = load_params(airframe_folder(sc.airframe.jsbsim) / PARAMETER_FILE).aerodynamics.alpha_limits_deg[1]
        t, speed, h = r.history["t"], r.history["V"], r.history["p"][:, :, 2]
        after = t >= 30.0
        # the ground retires a failed UAV at V = 0: its lowest speed is read while airborne
        airborne = after[:, None] & (h > 1.0)
        low = np.where(airborne, speed, np.inf)
        k_low = np.argmin(low, axis=0)
        alpha_deg = np.degrees(np.where(after[:, None], r.history["alpha"], -np.inf)).max(axis=0)
        short = r.history["n_g"] - r.history["n_g_achieved"]
        binds = [first(after & (short[:, u] > 0.1)) for u in range(4)]
        below = [first(after & (h[:, u] < 70.0)) for u in range(4)]
        ends = r.metrics["faults"]["failed_uav_ends"]
        end = f"{ends[0]['status']} at {ends[0]['time_s']:.2f} s" if ends else f"{h[-1, uav - 1]:.1f} m up at the end"
        print(f"motor_{uav} 6-DOF: lowest airborne speeds "
              + ", ".join(f"{low[k_low[u], u]:.2f}" for u in range(4)) + " m/s (UAV 1-4) at "
              + f"{t[k_low].min():.2f}-{t[k_low].max():.2f} s; max alpha after the fault {alpha_deg.max():.2f} deg "
              f"(lift peak {peak:.1f} deg); "
              "achieved n short of the command by > 0.1 g first at "
              + ", ".join(f"{t[k]:.2f}" if k >= 0 else "-" for k in binds) + " s; below 70 m from "
              + ", ".join(f"{t[k]:.2f}" if k >= 0 else "-" for k in below) + " s; altitudes at the end "
              + ", ".join(f"{x:.1f}" for x in h[-1]) + f" m; failed UAV {uav}: {end}; run {r.status} at "
              f"{r.metrics['end_time_s']:.2f} s")


def link_loss_b() -> None:
    """The link sweep's 6-DOF run at 0.2 s latency and 60 % loss on paper_b: how it ends."""
    sc = scenario("paper_b", communication={"enabled": True, "update_rate_hz": 10.0, "latency_jitter_s": 0.05,
                                            "hold": "last", "latency_s": 0.2,
                                            "loss": {"model": "bernoulli", "probability": 0.6}})
    r = simulate(sc, "jsbsim")
    t, speed = r.history["t"], r.history["V"]
    u = int(r.metrics["fault_uav"]) - 1  # the UAV that ended the run
    k_low = int(np.argmin(speed[:, u]))
    last = t >= t[-1] - 3.0
    print(f"6-DOF: run {r.status} at {r.metrics['end_time_s']:.2f} s ({r.status_reason}); UAV {u + 1}: "
          f"lowest speed {speed[k_low, u]:.2f} m/s at {t[k_low]:.2f} s, max alpha {np.degrees(r.history['alpha'][:, u]).max():.2f} deg; "
          f"last 3 s: n command {r.history['n_g'][last, u].max():.2f} -> {r.history['n_g'][last, u].min():.2f} g, "
          f"pitch {np.degrees(r.history['theta'][last, u]).max():.0f} -> {np.degrees(r.history['theta'][last, u]).min():.0f} deg")


FACTS = {f.__name__: f for f in (thrust_a, drag_rho, no_gust_a, side_b, braking_b, warning_b, sink_b, dive_grid16,
                                 rk4_step, bias_sum, glide_a, motor_a, motor_sink_a,
                                 link_loss_b)}


def main(names: list[str]) -> int:
    unknown = [n for n in names if n not in FACTS]
    if unknown:
        print(f"unknown fact {unknown[0]!r}; expected one of {', '.join(FACTS)}", file=sys.stderr)
        return 2
    for name in names or FACTS:
        print(f"## {name}: {FACTS[name].__doc__.splitlines()[0]}")
        FACTS[name]()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
