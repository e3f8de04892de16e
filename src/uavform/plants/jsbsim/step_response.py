"""Step responses of an airframe's inner-loop autopilots (run by ``uavform autopilot-test
[--airframe NAME]``; default the uav20 at 40, 55 and 70 m/s, else the airframe's design speeds).

Every case starts from a JSBSim trim at the given speed and 80 m (autopilot disengaged),
engages bumplessly, holds the trimmed commands for ``T_STEP`` seconds, then steps one command:

* ``ng``: load factor +0.5 g and -0.5 g from the trimmed 1 g, bank 0, trimmed thrust.
* ``bank``: 0 -> 60 deg (from level trim) and 60 -> -60 deg (from a trimmed 60 deg turn).
  While banking the load factor follows ``cos(gamma) / cos(bank achieved)`` (clipped to the
  2 g limit), what an altitude-holding guidance would ask for.
* ``thrust``: 40 -> 100 N (40 N held from engagement), load factor 1 g, bank 0. The rise is
  the motor's first-order spool lag (tau = 0.3 s: t90 = 0.69 s), not compensated.
* ``combined``: bank 60 deg with n = 2 g together, in still air, in moderate Dryden
  turbulence (MIL-F-8785C, W20 = 15.4 m/s) and with the scenario's default autopilot sensor
  noise (sensing.py; white noise only, the attitude bias left out); RMS tracking errors of
  the true values after the step.
* ``steady``: trimmed flight, engaged, nothing commanded: RMS of the surface motion
  (a limit cycle would show here), with perfect and with noisy sensors.

Metrics: rise time from the step to 90 % of the change; overshoot beyond the target in % of
the change; settling time to stay within 5 % of the change; steady error =
|mean(achieved - target)| over the last 0.5 s; |beta| max over the whole case. All but |beta|
are read over the *measured span*: for the load-factor and bank steps, from the step until the
airspeed first leaves ``SPEED_BAND`` (10 %) of the trimmed speed, or the case's end (the
thrust map does not depend on the speed: its span is the whole case). The specs are those of a step
response at a speed: the short period and the roll are seconds faster than the phugoid, and
with the thrust held a sustained pull-up trades speed for height (about g sin gamma), a
push-over the reverse. Past the band it is the response at another speed, and on the uav7 at
24 m/s (1.74 times its stall speed) the 3 s pull-up at 1.5 g ends stalled at 15 m/s: a steady
error read there would measure the stall the command asks for, not the loop.
"""

from __future__ import annotations

import math
from pathlib import Path
from dataclasses import dataclass, field, replace

import numpy as np

from uavform.airframes.design import BANK_T90_ALLOWANCE, BANK_T90_S, bank_t90_spec_s
from uavform.config.scenario import Sensing
from uavform.guidance.sensing import autopilot_sensor_noise
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe
from uavform.plants.jsbsim.autopilot import Autopilot
from uavform.textformat import fixed, md_table, number

ALTITUDE_M = 80.0
SPEEDS_MPS = (40.0, 55.0, 70.0)
T_STEP = 0.5            # s of trimmed, engaged flight before the step
SETTLE_BAND = 0.05      # settling band, fraction of the step size
STEADY_WINDOW = 0.5     # s at the end over which the steady error is averaged
SPEED_BAND = 0.10       # the measured span ends where |V - V_trim| first exceeds this x V_trim
SPEED_BOUND_CHANNELS = ("ng", "bank")   # the loops whose response depends on the speed
THRUST_SPAN_LAGS = 5.0  # an engine's thrust step is held and flown this many of its lags (99 % of a first-order lag)
# the thrust's steady error: the uav20's 1 N of its 125 N, as a share of an airframe's maximum
# thrust where that is more (a thrust loop on a 1,800 N engine is not held to 1 N)
THRUST_STEADY_SHARE = 1.0 / 125.0
# MIL-F-8785C's "moderate" W20 (light 7.7, moderate 15.4, severe 23.2 m/s: 15, 30, 45 knots)
TURBULENCE_W20_MPS = 15.433333333333334
CHANNELS = ("ng", "bank", "thrust")
SENSED = Sensing(enabled=True, attitude_bias_sigma_deg=0.0)  # the defaults' white noise, no bias

# Logged every step: name -> (property, scale from its SI unit to the unit in the name).
LOG = {
    "alpha_deg": (props.ALPHA_DEG, 1.0),
    "beta_deg": (props.BETA_DEG, 1.0),
    "elevator_deg": (props.ELEVATOR, math.degrees(1.0)),
    "aileron_deg": (props.AILERON, math.degrees(1.0)),
    "rudder_deg": (props.RUDDER, math.degrees(1.0)),
    "throttle": (props.THROTTLE, 1.0),
    "airspeed_mps": (props.AIRSPEED, 1.0),
    "altitude_m": (props.ALTITUDE, 1.0),
}


@dataclass(frozen=True)
class Case:
    """One step response to fly."""

    channel: str                    # ng, bank, thrust, combined, steady
    speed_mps: float
    start: float                    # commanded value before the step (g, deg, N)
    end: float                      # after the step
    duration_s: float = 3.0         # after the step
    trim_bank_deg: float = 0.0
    turbulence: bool = False
    sensor_noise: bool = False
    seed: int = 1
    hold_s: float = T_STEP          # engaged flight at the start command before the step

    @property
    def label(self) -> str:
        unit = {"ng": "g", "bank": "deg", "thrust": "N"}.get(self.channel, "")
        text = f"{self.channel} {self.start:g} -> {self.end:g} {unit} at {self.speed_mps:g} m/s"
        return text + (" (turbulence)" if self.turbulence else "") + (" (sensor noise)" if self.sensor_noise else "")


@dataclass
class History:
    t: np.ndarray
    cmd: dict[str, np.ndarray]          # ng, bank_deg, thrust_n
    achieved: dict[str, np.ndarray]
    log: dict[str, np.ndarray] = field(default_factory=dict)


def thrust_step(thrust_max_n: float = 125.0) -> tuple[float, float]:
    """The thrust step: 32 % -> 80 % of the motor's maximum (40 -> 100 N on the uav20)."""
    return 0.32 * thrust_max_n, 0.8 * thrust_max_n


def standard_cases(speeds=SPEEDS_MPS, thrust_max_n: float = 125.0, roll=None, thrust_lag_s: float = 0.0) -> list[Case]:
    """The step cases at ``speeds``; ``roll`` (speed -> (roll-mode tau, roll-rate limit), as
    :func:`~uavform.airframes.foreign.roll_physics` gives) makes each bank step last at least
    twice its rise-time specification, so its steady error is read after the rise; an engine
    whose thrust lags the throttle by ``thrust_lag_s`` (63 %) holds the thrust step's start and
    flies it for ``THRUST_SPAN_LAGS`` lags where that is longer than the 3 s case."""
    t0, t1 = thrust_step(thrust_max_n)
    thrust_span = THRUST_SPAN_LAGS * thrust_lag_s
    thrust = (Case("thrust", 0.0, t0, t1, thrust_span, hold_s=thrust_span) if thrust_span > 3.0 else
              Case("thrust", 0.0, t0, t1, 3.0))
    cases = []
    for v in speeds:
        bank = [3.0, 3.0]
        if roll is not None and v in roll:
            bank = [max(3.0, 2.0 * bank_t90_spec_s(change, roll[v][1], roll[v][0])) for change in (60.0, 120.0)]
        cases += [Case("ng", v, 1.0, 1.5), Case("ng", v, 1.0, 0.5),
                  Case("bank", v, 0.0, 60.0, bank[0]), Case("bank", v, 60.0, -60.0, bank[1], trim_bank_deg=60.0),
                  replace(thrust, speed_mps=v)]
    return cases


def manoeuvre_cases(speeds=SPEEDS_MPS) -> list[Case]:
    cases = []
    for v in speeds:
        cases += [Case("combined", v, 0.0, 60.0, 6.0), Case("combined", v, 0.0, 60.0, 6.0, turbulence=True),
                  Case("combined", v, 0.0, 60.0, 6.0, sensor_noise=True),
                  Case("steady", v, 0.0, 0.0, 10.0), Case("steady", v, 0.0, 0.0, 10.0, sensor_noise=True)]
    return cases


def manoeuvre_name(row: dict) -> str:
    return row["channel"] + (" + turbulence" if row["turbulence"] else "") + (
        " + sensor noise" if row["sensor_noise"] else "")


def fly(case: Case, dt: float = 1.0 / 120.0, airframe="uav20") -> History:
    """Trim, engage, hold, step, and log every FDM step (``airframe``: a name or a folder)."""
    from uavform.airframes.foreign import resolve_folder  # noqa: PLC0415 (start-up time)

    airframe = Airframe(dt, airframe=resolve_folder(airframe))
    airframe.trim(case.speed_mps, bank_deg=case.trim_bank_deg, altitude_m=ALTITUDE_M)
    ap = Autopilot(airframe)
    n0, phi0, thrust0 = ap.engage()
    if case.turbulence:
        airframe.set_turbulence(TURBULENCE_W20_MPS, case.seed)
    if case.sensor_noise:
        ap.set_sensor_noise(autopilot_sensor_noise(SENSED, 1, case.seed)[0])
    readers = {k: (airframe.properties.getter(p), s) for k, (p, s) in LOG.items()}
    steps = int(round((case.hold_s + case.duration_s) / dt))
    t = np.arange(1, steps + 1) * dt - case.hold_s   # time of the state after each step, step at 0
    cmd = np.empty((steps, 3))
    ach = np.empty((steps, 3))
    log = np.empty((steps, len(readers)))
    ng_cmd, bank_cmd, thrust_cmd = n0, phi0, thrust0
    if case.channel == "bank":
        bank_cmd = math.radians(case.start)
    elif case.channel == "thrust":
        thrust_cmd = case.start
    for i in range(steps):
        stepped = i * dt >= case.hold_s
        if stepped:
            if case.channel == "ng":
                ng_cmd = case.end
            elif case.channel in ("bank", "combined"):
                bank_cmd = math.radians(case.end)
            elif case.channel == "thrust":
                thrust_cmd = case.end
            if case.channel == "combined":
                ng_cmd = 2.0
        if case.channel == "bank":
            ng_cmd = min(2.0, 1.0 / max(math.cos(ap.achieved()[1]), 0.5))
        ap.command(ng_cmd, bank_cmd, thrust_cmd)
        airframe.step()
        cmd[i] = ng_cmd, math.degrees(bank_cmd), thrust_cmd
        n, phi, thrust = ap.achieved()
        ach[i] = n, math.degrees(phi), thrust
        log[i] = [read() * s for read, s in readers.values()]
    names = ("ng", "bank_deg", "thrust_n")
    return History(t, {k: cmd[:, j] for j, k in enumerate(names)},
                   {k: ach[:, j] for j, k in enumerate(names)},
                   {k: log[:, j] for j, k in enumerate(readers)})


_SIGNAL = {"ng": "ng", "bank": "bank_deg", "thrust": "thrust_n"}


def step_metrics(case: Case, h: History) -> dict:
    """Rise/overshoot/settling/steady error of the stepped channel over the measured span
    (:func:`measured_span_end`); |beta| max throughout."""
    y = h.achieved[_SIGNAL[case.channel]]
    after = (h.t >= 0) & (h.t <= measured_span_end(case, h))
    t, y = h.t[after], y[after]
    start, end = case.start, case.end
    if case.channel == "ng":       # from the trimmed value, exactly where the step starts
        start = float(h.achieved["ng"][h.t < 0][-1])
    change = end - start
    progress = (y - start) / change
    reached = np.nonzero(progress >= 0.9)[0]
    rise = float(t[reached[0]]) if reached.size else math.nan
    overshoot = max(0.0, float(np.max(progress) - 1.0)) * 100.0
    outside = np.nonzero(np.abs(y - end) > SETTLE_BAND * abs(change))[0]
    settling = float(t[outside[-1] + 1]) if outside.size and outside[-1] + 1 < t.size else (
        math.nan if outside.size else 0.0)
    tail = t >= t[-1] - STEADY_WINDOW
    return {
        "channel": case.channel, "speed_mps": case.speed_mps, "from": start, "to": end,
        "rise_time_s": rise, "overshoot_pct": overshoot, "settling_time_s": settling,
        "steady_error": abs(float(np.mean(y[tail] - end))),
        "max_abs_beta_deg": float(np.max(np.abs(h.log["beta_deg"]))),
        "span_end_s": float(t[-1]),
    }


def measured_span_end(case: Case, h: History) -> float:
    """Time from the step at which the airspeed first leaves ``SPEED_BAND`` of the trimmed
    speed (the last sample inside it), or the case's last sample. Only the aerodynamic loops
    (``SPEED_BOUND_CHANNELS``) are bounded so: the thrust map does not depend on the speed."""
    after = h.t >= 0
    t, v = h.t[after], h.log["airspeed_mps"][after]
    if case.channel not in SPEED_BOUND_CHANNELS:
        return float(t[-1])
    outside = np.nonzero(np.abs(v - case.speed_mps) > SPEED_BAND * case.speed_mps)[0]
    return float(t[outside[0] - 1]) if outside.size and outside[0] > 0 else float(t[-1])


def manoeuvre_metrics(case: Case, h: History) -> dict:
    """RMS tracking errors after the commands have been reached (1 s after the step), and the
    surface motion RMS (about the mean) for the steady case."""
    keep = h.t >= (1.0 if case.channel == "combined" else 0.0)
    err = {k: h.achieved[k][keep] - h.cmd[k][keep] for k in ("ng", "bank_deg")}
    row = {"channel": case.channel, "speed_mps": case.speed_mps, "turbulence": case.turbulence,
           "sensor_noise": case.sensor_noise,
           "rms_ng_error": float(np.sqrt(np.mean(err["ng"] ** 2))),
           "rms_bank_error_deg": float(np.sqrt(np.mean(err["bank_deg"] ** 2))),
           "max_abs_beta_deg": float(np.max(np.abs(h.log["beta_deg"]))),
           "rms_beta_deg": float(np.sqrt(np.mean(h.log["beta_deg"][keep] ** 2))),
           "altitude_change_m": float(h.log["altitude_m"][-1] - h.log["altitude_m"][0]),
           "min_airspeed_mps": float(np.min(h.log["airspeed_mps"]))}
    for s in ("elevator_deg", "aileron_deg", "rudder_deg"):
        row[f"rms_{s}"] = float(np.std(h.log[s][keep]))
    return row


# The specifications: channel -> metric -> limit (None: reported, not specified).
SPEC = {
    "ng": {"rise_time_s": 0.6, "overshoot_pct": 15.0, "steady_error": 0.02},
    "bank": {"rise_time_s": 1.5, "overshoot_pct": 10.0, "steady_error": 0.5, "max_abs_beta_deg": 3.0},
    "thrust": {"steady_error": 1.0},
}
UNITS = {"ng": "g", "bank": "deg", "thrust": "N"}


def design_speeds(airframe="uav20") -> tuple[float, ...]:
    """The airframe's design speeds (its parameter file's envelope), else 40, 55, 70 m/s."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time)
    from uavform.plants.jsbsim.params import PARAMETER_FILE, load_params  # noqa: PLC0415 (start-up time)

    from uavform.airframes.foreign import resolve_folder, stamp  # noqa: PLC0415 (start-up time)

    path = airframe_folder(airframe) / PARAMETER_FILE
    if not path.is_file() and (info := stamp(resolve_folder(airframe))) is not None:
        return tuple(info["design_speeds_mps"])   # a foreign aircraft: from its trim sweep
    return tuple(load_params(path).envelope.design_speeds_mps) if path.is_file() else SPEEDS_MPS


def thrust_max(airframe="uav20") -> float:
    """The airframe's maximum thrust (its parameter file), else the uav20's 125 N."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time)
    from uavform.plants.jsbsim.params import PARAMETER_FILE, load_params  # noqa: PLC0415 (start-up time)

    from uavform.airframes.foreign import resolve_folder, stamp  # noqa: PLC0415 (start-up time)

    path = airframe_folder(airframe) / PARAMETER_FILE
    if not path.is_file() and (info := stamp(resolve_folder(airframe))) is not None:
        return float(info["envelope"]["thrust_max_n"])   # a foreign aircraft: its declared envelope
    return load_params(path).motor.thrust_max_n if path.is_file() else 125.0


def run_all(speeds=SPEEDS_MPS, airframe="uav20") -> tuple[list[dict], list[dict], dict]:
    """All step and manoeuvre cases: (step rows, manoeuvre rows, histories by case label)."""
    from uavform.airframes.foreign import roll_physics  # noqa: PLC0415 (start-up time: JSBSim)

    steps, manoeuvres, histories = [], [], {}
    roll = roll_physics(airframe)
    thrust_n, lag_s = _motor(airframe)
    for case in standard_cases(speeds, thrust_n, roll, lag_s):
        h = histories[case.label] = fly(case, airframe=airframe)
        row = step_metrics(case, h)
        row["spec"] = spec_of(row, roll.get(case.speed_mps), thrust_n)
        steps.append(row)
    for case in manoeuvre_cases(speeds):
        h = histories[case.label] = fly(case, airframe=airframe)
        manoeuvres.append(manoeuvre_metrics(case, h))
    return steps, manoeuvres, histories


def spec_of(row: dict, roll: tuple[float, float] | None = None, thrust_max_n: float | None = None) -> dict:
    """The specification of a step row: ``SPEC``, the bank step's rise time from the
    airframe's roll physics where ``roll`` (roll-mode tau [s], roll-rate limit [rad/s]) is
    known (:func:`~uavform.airframes.design.bank_t90_spec_s`), the thrust's steady error
    ``THRUST_STEADY_SHARE`` of ``thrust_max_n`` where that is more than SPEC's."""
    spec = dict(SPEC[row["channel"]])
    if row["channel"] == "bank" and roll is not None:
        spec["rise_time_s"] = float(round(bank_t90_spec_s(row["to"] - row["from"], roll[1], roll[0]), 2))
    if row["channel"] == "thrust" and thrust_max_n is not None:
        spec["steady_error"] = float(round(max(spec["steady_error"], THRUST_STEADY_SHARE * thrust_max_n), 1))
    return spec


def passes(row: dict) -> bool:
    return all(row[k] <= limit for k, limit in row.get("spec", SPEC[row["channel"]]).items())


# -- figures ---------------------------------------------------------------------------------
SPEED_COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _color(speed: float, speeds) -> str:
    """One colour per design speed, slowest first (any airframe's envelope)."""
    return SPEED_COLORS[sorted(speeds).index(speed) % len(SPEED_COLORS)]


def _figure(rows: int, cols: int):
    from matplotlib.figure import Figure  # noqa: PLC0415 (start-up time: matplotlib, only for the figures)
    return Figure(figsize=(5.0 * cols, 1.9 * rows + 0.8), dpi=80, layout="constrained")


SPAN_STYLE = {"ls": (0, (1, 1)), "lw": 2.0}   # the end of a measured span (vertical line)


def _legend(fig, speeds, span_marked: bool = False) -> None:
    from matplotlib.lines import Line2D  # noqa: PLC0415 (start-up time: matplotlib)
    handles = [Line2D([], [], color=_color(v, speeds), label=f"{v:g} m/s") for v in speeds]
    handles += [Line2D([], [], color="k", ls="--", lw=1, label="commanded"),
                Line2D([], [], color="k", label="achieved / alpha / elevator"),
                Line2D([], [], color="k", ls=":", label="beta / aileron"),
                Line2D([], [], color="k", ls="-.", label="rudder")]
    if span_marked:
        handles.append(Line2D([], [], color="k", label=f"measured span ends (V leaves {SPEED_BAND:.0%})",
                              **SPAN_STYLE))
    # one row where the figure is wide enough (two or more columns of panels) for up to seven
    # entries, else rows of four (or three on a one-column figure)
    wide = fig.get_size_inches()[0] >= 10
    ncols = len(handles) if wide and len(handles) <= 7 else (4 if wide else 3)
    fig.legend(handles=handles, loc="outside lower center", ncols=ncols, fontsize=8)


def _step_figure(title: str, signal: str, ylabel: str, columns, histories, speeds):
    """Rows: command vs achieved, alpha/beta, surfaces, throttle; one column per step."""
    fig = _figure(4, len(columns))
    axes = fig.subplots(4, len(columns), sharex=True, squeeze=False)
    span_marked = False
    for j, (col_title, case_of) in enumerate(columns):
        for v in speeds:
            h = histories[case_of(v).label]
            c = _color(v, speeds)
            axes[0, j].plot(h.t, h.cmd[signal], color=c, ls="--", lw=1)
            axes[0, j].plot(h.t, h.achieved[signal], color=c)
            axes[1, j].plot(h.t, h.log["alpha_deg"], color=c)
            axes[1, j].plot(h.t, h.log["beta_deg"], color=c, ls=":")
            axes[2, j].plot(h.t, h.log["elevator_deg"], color=c)
            axes[2, j].plot(h.t, h.log["aileron_deg"], color=c, ls=":")
            axes[2, j].plot(h.t, h.log["rudder_deg"], color=c, ls="-.")
            axes[3, j].plot(h.t, h.log["throttle"], color=c)
            end = measured_span_end(case_of(v), h)
            if end < h.t[-1] - 1e-9:
                span_marked = True
                axes[0, j].axvline(end, color=c, **SPAN_STYLE)
        axes[0, j].set_title(col_title, fontsize=10)
        axes[-1, j].set_xlabel("time from the step [s]")
    for ax, label in zip(axes[:, 0], (ylabel, "alpha, beta [deg]", "surfaces [deg]", "throttle [0..1]")):
        ax.set_ylabel(label)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle(title, fontsize=11)
    _legend(fig, speeds, span_marked)
    return fig


def _combined_figure(histories, speeds):
    variants = [("still air", {}),
                (f"Dryden turbulence, W20 = {TURBULENCE_W20_MPS:.1f} m/s", {"turbulence": True}),
                ("still air, sensor noise", {"sensor_noise": True})]
    fig = _figure(4, len(variants))
    axes = fig.subplots(4, len(variants), sharex=True, sharey="row", squeeze=False)
    for j, (title, variant) in enumerate(variants):
        lw = 0.8 if variant else 1.5
        for v in speeds:
            h = histories[Case("combined", v, 0.0, 60.0, 6.0, **variant).label]
            c = _color(v, speeds)
            axes[0, j].plot(h.t, h.cmd["ng"], color=c, ls="--", lw=1)
            axes[0, j].plot(h.t, h.achieved["ng"], color=c, lw=lw)
            axes[1, j].plot(h.t, h.cmd["bank_deg"], color=c, ls="--", lw=1)
            axes[1, j].plot(h.t, h.achieved["bank_deg"], color=c, lw=lw)
            axes[2, j].plot(h.t, h.log["alpha_deg"], color=c, lw=0.8)
            axes[2, j].plot(h.t, h.log["beta_deg"], color=c, ls=":")
            axes[3, j].plot(h.t, h.log["elevator_deg"], color=c, lw=0.8)
            axes[3, j].plot(h.t, h.log["aileron_deg"], color=c, ls=":", lw=0.8)
            axes[3, j].plot(h.t, h.log["rudder_deg"], color=c, ls="-.", lw=0.8)
        axes[0, j].set_title(title, fontsize=10)
        axes[-1, j].set_xlabel("time from the step [s]")
    for ax, label in zip(axes[:, 0], ("load factor [g]", "bank mu [deg]", "alpha, beta [deg]",
                                      "surfaces [deg]")):
        ax.set_ylabel(label)
    for ax in axes.flat:
        ax.grid(True, alpha=0.3)
    fig.suptitle("Combined manoeuvre: bank 0 -> 60 deg with n 1 -> 2 g", fontsize=11)
    _legend(fig, speeds)
    return fig


def figures(histories, speeds, thrust_max_n: float = 125.0) -> dict:
    """name -> Figure."""
    t0, t1 = thrust_step(thrust_max_n)
    return {
        "ng": _step_figure("Load-factor steps (bank 0, trimmed thrust)", "ng", "load factor [g]",
                           [("n 1 -> 1.5 g", lambda v: Case("ng", v, 1.0, 1.5)),
                            ("n 1 -> 0.5 g", lambda v: Case("ng", v, 1.0, 0.5))], histories, speeds),
        "bank": _step_figure("Bank steps (n = 1 / cos mu, limited to 2 g)", "bank_deg", "bank mu [deg]",
                             [("bank 0 -> 60 deg", lambda v: Case("bank", v, 0.0, 60.0, 3.0)),
                              ("bank 60 -> -60 deg", lambda v: Case("bank", v, 60.0, -60.0, 3.0,
                                                                    trim_bank_deg=60.0))],
                             histories, speeds),
        "thrust": _step_figure("Thrust step (n 1 g, bank 0; through the motor lag)", "thrust_n",
                               "thrust [N]", [(f"thrust {t0:g} -> {t1:g} N",
                                               lambda v: Case("thrust", v, t0, t1, 3.0))],
                               histories, speeds),
        "combined": _combined_figure(histories, speeds),
    }


def png(fig) -> bytes:
    """``fig`` as the project's compact adaptive-palette PNG (reporting.canvas)."""
    from uavform.reporting.canvas import png_bytes  # noqa: PLC0415 (start-up time: matplotlib)

    return png_bytes(fig)


# -- report ----------------------------------------------------------------------------------
def fmt(value: float, digits: int) -> str:
    """``value`` with ``digits`` decimals; ``n/a`` where the case did not reach it."""
    return fixed(value, digits, missing="n/a")


def _motor(airframe) -> tuple[float, float]:
    """The airframe's (maximum thrust [N], spool time constant [s]); the uav20's without a file."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time)
    from uavform.plants.jsbsim.params import PARAMETER_FILE, load_params  # noqa: PLC0415 (start-up time)

    from uavform.airframes.foreign import resolve_folder, stamp  # noqa: PLC0415 (start-up time)

    path = airframe_folder(airframe) / PARAMETER_FILE
    if not path.is_file() and (info := stamp(resolve_folder(airframe))) is not None:
        # the thrust loop, no spool model: the lag of its engine's thrust behind the throttle
        return float(info["envelope"]["thrust_max_n"]), float(info.get("thrust_lag_s", 0.0))
    if not path.is_file():
        return 125.0, 0.3
    motor = load_params(path).motor
    return motor.thrust_max_n, motor.spool_tau_s


def markdown(steps: list[dict], manoeuvres: list[dict], image_prefix: str | None, airframe: str = "uav20") -> str:
    from uavform.airframes.foreign import resolve_folder, stamp  # noqa: PLC0415 (start-up time)

    name = Path(str(airframe)).name
    thrust_n, spool_s = _motor(airframe)
    spool_t90 = spool_s * math.log(10.0)
    option = "" if name == "uav20" else f" --airframe {name}"
    foreign = stamp(resolve_folder(airframe)) is not None
    loops = ("Loops: the generated copy's `Systems/uavform-autopilot.xml` (`src/uavform/airframes/foreign.py`), "
             "designed on the aircraft's own linearisation at its design speeds." if foreign else
             f"Loops: `aircraft/{name}/Systems/autopilot.xml`, gains from `aircraft/{name}/airframe.yaml`.")
    thrust_line = ("* thrust: a PI loop on the engine's achieved thrust moves the throttle (a piston engine's "
                   f"throttle is not thrust); the thrust lags the throttle by {spool_s:.2f} s (63 % of a throttle "
                   "step's change, measured on the bare aircraft at its reference speed: the propeller's RPM), so "
                   f"the step's start is held and the step flown for {THRUST_SPAN_LAGS:g} lags where that exceeds "
                   f"3 s; its steady-error spec is {THRUST_STEADY_SHARE * 100:g} % of the {thrust_n:g} N maximum "
                   "(the uav20's 1 N of 125 N)." if foreign else
                   f"* thrust: throttle = T / {thrust_n:g} N through the motor's linear map; the {spool_s:g} s spool "
                   f"lag is left in (its own t90 is {spool_t90:.2f} s).")
    thrust_note = ("* Thrust: the loop's integral takes the error out; the rise and settling include the "
                   "engine's lag, which no throttle gain removes (a faster PI overshoots)." if foreign else
                   f"* Thrust rise is the motor's: first-order spool lag tau = {spool_s:g} s (t90 = {spool_t90:.2f} s), "
                   f"deliberately not compensated; the steady error is the map's (throttle = T / {thrust_n:g} N is exact).")
    lines = [
        f"# {name} inner-loop autopilots: step responses",
        "",
        f"Generated by `uavform autopilot-test{option}`. Each case starts from a JSBSim trim at 80 m "
        "(autopilot disengaged), engages bumplessly and steps one command 0.5 s later; "
        f"FDM rate 120 Hz. {loops}",
        "",
        "* load factor tracked: `(L + T sin alpha) / (m g)`, every non-gravitational force normal "
        "to the velocity (the n of the paper's (4));",
        "* bank tracked: the wind-axis bank mu about the air-relative velocity (the phi of (4));",
        "* during bank steps the load factor follows `1 / cos(mu achieved)` (limited to 2 g);",
        thrust_line,
        "",
        "Rise: step to 90 % of the change. Overshoot: % of the change. Settling: to stay within 5 % "
        "of the change. Steady error: |mean error| over the last 0.5 s of the measured span (units of "
        "the channel). Spec in brackets; a failed spec is marked **FAIL**. The bank step's rise spec follows "
        f"the airframe's roll: {BANK_T90_S:g} s, or {BANK_T90_ALLOWANCE:g} x the least time its roll allows "
        "(one roll-mode time constant, then 90 % of the change at the roll-rate limit the autopilot flies) where "
        f"that is longer (`src/uavform/airframes/design.py`, `bank_t90_spec_s`; {BANK_T90_ALLOWANCE:g} = what "
        f"{BANK_T90_S:g} s asks of the uav20 in its 60 → -60 deg step at 40 m/s); such a step is flown for twice "
        "its spec.",
        "",
        f"Measured span: the load-factor and bank steps are read from the step until the airspeed first "
        f"leaves {SPEED_BAND:.0%} of the trimmed speed (or the case's end); |beta| over the whole case. "
        "These are a loop's responses at a speed: the short period and the roll settle in a fraction "
        "of a second, while a sustained pull-up at held thrust is the start of a loop that trades "
        "speed for height (about g sin gamma) and a push-over the reverse, so past the band the step "
        "is one at another speed; near the lowest design speed the 3 s pull-up at 1.5 g may end "
        "stalled, and a steady error read there would measure the stall, not the loop. The thrust "
        "map does not depend on the speed: its span is the whole case.",
        "",
    ]
    step_rows = []
    for r in steps:
        spec = r.get("spec", SPEC[r["channel"]])
        unit = UNITS[r["channel"]]

        def cell(key, digits):
            text = fmt(r[key], digits)
            if key in spec:
                text += f" (≤ {spec[key]:g})"
            return text
        step_rows.append([r["channel"], f"{r['speed_mps']:g}", f"{r['from']:.3g} → {r['to']:.3g} {unit}",
                          cell("rise_time_s", 3), cell("overshoot_pct", 1), fmt(r["settling_time_s"], 2),
                          cell("steady_error", 3), cell("max_abs_beta_deg", 2), f"{r['span_end_s']:.2f}",
                          "ok" if passes(r) else "**FAIL**"])
    lines += [md_table(["channel", "V [m/s]", "step", "rise [s]", "overshoot [%]", "settling [s]", "steady error",
                        "max abs beta [deg]", "span [s]", "spec"], step_rows).rstrip("\n")]
    lines += [
        "",
        "## Combined manoeuvre, turbulence and steady flight",
        "",
        "Combined: bank 0 → 60 deg with n 1 → 2 g at once, held 6 s; RMS errors from 1 s after "
        f"the step. Turbulence: JSBSim Dryden (MIL-F-8785C, `turb-type` 3), W20 = "
        f"{TURBULENCE_W20_MPS:.1f} m/s (the milspec's \"moderate\"). Steady: trimmed level flight, "
        "engaged, 10 s; surface RMS about the mean (a limit cycle would show here). Sensor noise: the "
        "scenario's default autopilot sensor errors (`sensing`, white per JSBSim sample: "
        f"attitude {SENSED.attitude_sigma_deg:g} deg, rates {SENSED.rate_sigma_dps:g} deg/s, alpha/beta "
        f"{SENSED.airdata_angle_sigma_deg:g} deg, airspeed {SENSED.airspeed_sigma_mps:g} m/s, load factor "
        f"{SENSED.load_factor_sigma_g:g} g; the attitude bias left out); the errors are those of the true "
        "values.",
        "",
    ]
    manoeuvre_rows = [[manoeuvre_name(r), f"{r['speed_mps']:g}", f"{r['rms_ng_error']:.4f}",
                       f"{r['rms_bank_error_deg']:.3f}", f"{r['max_abs_beta_deg']:.2f}", f"{r['rms_beta_deg']:.3f}",
                       f"{number(r['rms_elevator_deg'], 2)} / {number(r['rms_aileron_deg'], 2)} / "
                       f"{number(r['rms_rudder_deg'], 2)}", f"{r['min_airspeed_mps']:.1f}"] for r in manoeuvres]
    lines += [md_table(["case", "V [m/s]", "RMS n error [g]", "RMS bank error [deg]", "max abs beta [deg]",
                        "RMS beta [deg]", "RMS elevator / aileron / rudder [deg]", "min V [m/s]"],
                       manoeuvre_rows).rstrip("\n")]
    lines += [
        "",
        "Notes:",
        "",
        thrust_note,
        "* Turbulence: a vertical gust w changes alpha by w / V and the lift by qbar S C_L_alpha w / V, "
        "so the open-loop load-factor disturbance grows with V (estimated 1.5 g RMS at 55 m/s for the "
        "20 kg, 1.37 m2 uav20); the elevator loop removes the slow part, but the Dryden spectrum "
        "has energy above the short-period bandwidth (a few rad/s), which stays in the RMS error. "
        "That is a fidelity effect of the 6-DOF level, not a tuning fault: the point-mass model (4) "
        "realises n instantly.",
        "* Steady: the surface RMS in trimmed flight is the slow drift off the trim point "
        "(phugoid), not a limit cycle.",
    ]
    if image_prefix is not None:
        lines += ["", "## Figures", ""]
        lines += [f"![{name}]({image_prefix}{name}.png)" for name in ("ng", "bank", "thrust", "combined")]
    return "\n".join(lines) + "\n"
