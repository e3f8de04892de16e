"""The autopilots' sensors (issue 9): the wind-axis bank against steady turns, the sensor
noise statistics against their settings, and perfect sensors leaving the flight untouched."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe
from uavform.plants.jsbsim.autopilot import Autopilot, wind_axis_bank
from uavform.config.scenario import Sensing
from uavform.guidance.sensing import SensorNoise, autopilot_sensor_noise

G = 9.80665
N_SAMPLES = 4000
NOISE = SensorNoise(seed=12345, attitude_sigma_rad=math.radians(0.5), phi_bias_rad=math.radians(1.5),
                    theta_bias_rad=math.radians(-0.8), rate_sigma_rps=math.radians(1.0),
                    airdata_sigma_rad=math.radians(0.7), airspeed_sigma_mps=0.8, load_factor_sigma_g=0.03)
# sensed property, true property, expected bias, expected sigma (both read in SI)
CHANNELS = {
    "phi": (props.AP_SENSED_PHI, props.PHI, NOISE.phi_bias_rad, NOISE.attitude_sigma_rad),
    "theta": (props.AP_SENSED_THETA, props.THETA, NOISE.theta_bias_rad, NOISE.attitude_sigma_rad),
    "p": (props.AP_SENSED_P, props.ROLL_RATE, 0.0, NOISE.rate_sigma_rps),
    "q": (props.AP_SENSED_Q, props.PITCH_RATE, 0.0, NOISE.rate_sigma_rps),
    "r": (props.AP_SENSED_R, props.YAW_RATE, 0.0, NOISE.rate_sigma_rps),
    "alpha": (props.AP_SENSED_ALPHA, props.ALPHA, 0.0, NOISE.airdata_sigma_rad),
    "beta": (props.AP_SENSED_BETA, props.BETA, 0.0, NOISE.airdata_sigma_rad),
    "airspeed": (props.AP_SENSED_AIRSPEED, props.AIRSPEED, 0.0, NOISE.airspeed_sigma_mps),
    "load_factor": (props.AP_NG_MEASURED, props.AP_NG_ACHIEVED, 0.0, NOISE.load_factor_sigma_g),
}
# Within a JSBSim step the integration comes first, then the FCS (the autopilot), then the
# air data and the forces: the sensors see this step's attitude and rates but the previous
# step's alpha, beta and airspeed, so those are compared with their values before the step.
READ_BEFORE_THE_STEP = {"alpha", "beta", "airspeed"}


def sensor_errors(noise: SensorNoise, samples: int = N_SAMPLES) -> dict[str, np.ndarray]:
    """sensed - true of every channel over ``samples`` JSBSim steps of trimmed straight flight,
    the autopilot disengaged so that the noise cannot move the aircraft."""
    airframe = Airframe()
    airframe.trim(55.0)
    Autopilot(airframe).set_sensor_noise(noise)
    before = [name in READ_BEFORE_THE_STEP for name in CHANNELS]
    errors = np.empty((samples, len(CHANNELS)))
    for k in range(samples):
        true_before = [airframe.get(true) for _, true, _, _ in CHANNELS.values()]
        airframe.step()
        errors[k] = [airframe.get(sensed) - (t0 if b else airframe.get(true))
                     for (sensed, true, _, _), t0, b in zip(CHANNELS.values(), true_before, before)]
    return {name: errors[:, j] for j, name in enumerate(CHANNELS)}


@pytest.fixture(scope="module")
def errors():
    return sensor_errors(NOISE)


@pytest.mark.parametrize("channel", CHANNELS)
def test_noise_mean_and_sigma_match_the_settings(errors, channel):
    _, _, bias, sigma = CHANNELS[channel]
    e = errors[channel]
    # 4-sigma bounds of the sample mean and the sample standard deviation
    assert abs(e.mean() - bias) < 4 * sigma / math.sqrt(e.size)
    assert abs(e.std() / sigma - 1.0) < 4 / math.sqrt(2 * e.size)


@pytest.mark.parametrize("channel", CHANNELS)
def test_noise_is_white(errors, channel):
    e = errors[channel] - errors[channel].mean()
    lag1 = np.dot(e[:-1], e[1:]) / np.dot(e, e)
    assert abs(lag1) < 4 / math.sqrt(e.size)


def test_channels_are_independent(errors):
    correlation = np.corrcoef(np.array(list(errors.values())))
    off_diagonal = correlation[~np.eye(len(CHANNELS), dtype=bool)]
    assert np.max(np.abs(off_diagonal)) < 4 / math.sqrt(N_SAMPLES)


def test_the_noise_is_set_by_its_seed():
    a = sensor_errors(NOISE, 50)
    b = sensor_errors(NOISE, 50)
    c = sensor_errors(replace(NOISE, seed=54321), 50)
    assert all(np.array_equal(a[k], b[k]) for k in CHANNELS)
    assert not any(np.array_equal(a[k], c[k]) for k in CHANNELS)


def test_perfect_sensors_are_the_true_values_to_the_bit():
    errors = sensor_errors(SensorNoise(seed=7), 20)
    assert all(np.all(e == 0.0) for e in errors.values())


def fly_turn(noise: SensorNoise | None, seconds: float = 12.0):
    """Trim at 55 m/s, engage, command a 30 deg level turn; (true bank, measured bank) histories."""
    airframe = Airframe()
    airframe.trim(55.0)
    ap = Autopilot(airframe)
    ap.engage()
    if noise is not None:
        ap.set_sensor_noise(noise)
    ap.command(1.0 / math.cos(math.radians(30.0)), math.radians(30.0), 80.0)
    true, measured, surfaces = [], [], []
    for _ in range(int(seconds * 120)):
        airframe.step()
        true.append(ap.achieved()[1])
        measured.append(ap.measured()[1])
        surfaces.append([airframe.get(s) for s in (props.ELEVATOR, props.AILERON, props.RUDDER)])
    return np.degrees(true), np.degrees(measured), np.array(surfaces)


def test_perfect_sensors_leave_the_flight_unchanged_whatever_the_seed():
    reference = fly_turn(None, 3.0)
    seeded = fly_turn(SensorNoise(seed=99), 3.0)
    assert all(np.array_equal(a, b) for a, b in zip(reference, seeded))


def test_the_autopilot_holds_the_measured_bank_so_a_roll_bias_tilts_the_true_one():
    bias_deg = 3.0
    true, measured, _ = fly_turn(SensorNoise(seed=3, phi_bias_rad=math.radians(bias_deg)))
    tail = slice(-240, None)   # the last 2 s, the turn settled
    assert np.mean(measured[tail]) == pytest.approx(30.0, abs=0.05)
    # mu follows the Euler roll through sin(mu) = sin(phi) cos(theta) (gamma, beta ~ 0),
    # d mu / d phi = cos(phi) cos(theta) / cos(mu) ~ 1 for the small theta of this turn
    assert np.mean(true[tail]) == pytest.approx(30.0 - bias_deg, abs=0.1)


def test_noisy_sensors_shake_the_surfaces_but_the_turn_is_still_flown():
    clean_true, _, clean_surfaces = fly_turn(None)
    true, _, surfaces = fly_turn(replace(NOISE, phi_bias_rad=0.0, theta_bias_rad=0.0))
    tail = slice(-480, None)
    # the white noise reaches the aileron and rudder (columns 1, 2) through the rate feedback
    assert np.all(np.std(surfaces[tail, 1:], axis=0) > 5 * np.std(clean_surfaces[tail, 1:], axis=0))
    # ... and the loops filter it: the true bank stays within a fraction of the 0.5 deg noise
    assert np.sqrt(np.mean((true[tail] - 30.0) ** 2)) < 0.25
    assert np.mean(clean_true[tail]) == pytest.approx(30.0, abs=0.2)


@pytest.mark.parametrize("bank_deg", [20.0, 45.0, 60.0])
def test_wind_axis_bank_balances_a_trimmed_level_turn(bank_deg):
    """A steady level turn: n_g cos(mu) = 1 (the vertical balance) and the heading rate is
    g n_g sin(mu) / V, with n_g the autopilot's (L + T sin alpha) / (m g)."""
    airframe = Airframe()
    trim = airframe.trim(55.0, bank_deg=bank_deg)
    ap = Autopilot(airframe)
    n_g, mu, _ = ap.achieved()
    assert n_g * math.cos(mu) == pytest.approx(1.0, abs=2e-4)
    turn_rate = math.degrees(G * n_g * math.sin(mu) / trim.speed_mps)
    assert turn_rate == pytest.approx(trim.turn_rate_dps, rel=1e-3)
    assert ap.measured()[1] == pytest.approx(mu, abs=1e-9)


def test_wind_axis_bank_of_known_attitudes():
    # wings level, whatever the pitch and alpha: mu = 0
    assert wind_axis_bank(0.1, 0.0, 0.3, 0.0) == pytest.approx(0.0)
    # level flight (gamma = 0) with beta = 0 needs tan(theta) = tan(alpha) cos(phi); the body
    # down vector's lateral part is then sin(mu) = sin(phi) cos(theta)
    alpha, phi = math.radians(5.0), math.radians(40.0)
    theta = math.atan(math.tan(alpha) * math.cos(phi))
    assert math.sin(wind_axis_bank(alpha, 0.0, theta, phi)) == pytest.approx(math.sin(phi) * math.cos(theta), rel=1e-12)
    # arrays work element-wise
    out = wind_axis_bank(np.zeros(3), np.zeros(3), np.zeros(3), np.radians([-30.0, 0.0, 30.0]))
    assert np.allclose(np.degrees(out), [-30.0, 0.0, 30.0])


def test_scenario_settings_become_per_uav_noise():
    cfg = Sensing(enabled=True, attitude_sigma_deg=0.2, attitude_bias_sigma_deg=1.0, rate_sigma_dps=0.5,
                  airdata_angle_sigma_deg=0.4, airspeed_sigma_mps=0.6, load_factor_sigma_g=0.02)
    noise = autopilot_sensor_noise(cfg, 200, seed=4)
    assert noise == autopilot_sensor_noise(cfg, 200, seed=4)
    assert len({n.seed for n in noise}) == 200
    bias = np.degrees([[n.phi_bias_rad, n.theta_bias_rad] for n in noise])
    assert abs(bias.std() - 1.0) < 0.1
    first = noise[0]
    assert math.degrees(first.attitude_sigma_rad) == pytest.approx(0.2)
    assert math.degrees(first.rate_sigma_rps) == pytest.approx(0.5)
    assert math.degrees(first.airdata_sigma_rad) == pytest.approx(0.4)
    assert (first.airspeed_sigma_mps, first.load_factor_sigma_g) == (0.6, 0.02)


def _paper_a(seconds: float, **sensing):
    from uavform.config.scenario import load_scenario
    return load_scenario("scenarios/paper_a.yaml").with_changes(
        timing={"duration_s": seconds}, sensing={"enabled": True, **sensing})


QUIET_AUTOPILOT = dict(attitude_sigma_deg=0.0, attitude_bias_sigma_deg=0.0, rate_sigma_dps=0.0,
                       airdata_angle_sigma_deg=0.0, airspeed_sigma_mps=0.0, load_factor_sigma_g=0.0)


def test_the_6dof_run_with_sensor_noise_is_set_by_its_seed():
    from uavform.sim.loop import simulate
    sc = _paper_a(4.0)
    a, b, c = simulate(sc, "jsbsim", 1), simulate(sc, "jsbsim", 1), simulate(sc, "jsbsim", 2)
    for key in a.history:
        np.testing.assert_array_equal(a.history[key], b.history[key], err_msg=key)
    assert not np.array_equal(a.history["phi_achieved"], c.history["phi_achieved"])


def test_autopilot_sensor_settings_act_at_the_6dof_level_only():
    from uavform.sim.loop import simulate
    noisy, quiet = _paper_a(4.0), _paper_a(4.0, **QUIET_AUTOPILOT)
    pm_noisy, pm_quiet = simulate(noisy, "point-mass"), simulate(quiet, "point-mass")
    for key in pm_noisy.history:
        np.testing.assert_array_equal(pm_noisy.history[key], pm_quiet.history[key], err_msg=key)
    six_noisy, six_quiet = simulate(noisy, "jsbsim"), simulate(quiet, "jsbsim")
    # the same GNSS errors reach guidance in both (drawn in Python from the same seed) ...
    np.testing.assert_array_equal(six_noisy.history["nav_error_m"][0], six_quiet.history["nav_error_m"][0])
    # ... but the autopilots fly differently
    assert not np.array_equal(six_noisy.history["phi_achieved"], six_quiet.history["phi_achieved"])


def test_guidance_cancels_each_roll_bias_but_not_the_groups_common_one():
    """Each UAV's roll bias b_i tilts its true bank by -b_i; law (43)'s velocity terms answer
    within seconds by commanding b_i more bank, so the UAVs' true banks end up alike. What is
    left, a common tilt against the mean bias, is a lateral force on the whole group that only
    the leader's (slow) tracking term resists: the origin of the tracking offset of the sensing
    study (reports/findings.md)."""
    from uavform.sim.loop import simulate
    biased = _paper_a(10.0, **{**QUIET_AUTOPILOT, "attitude_bias_sigma_deg": 2.0})
    quiet = _paper_a(10.0, **QUIET_AUTOPILOT)
    a, b = simulate(biased, "jsbsim"), simulate(quiet, "jsbsim")
    bias = np.degrees([n.phi_bias_rad for n in autopilot_sensor_noise(biased.sensing, 4, biased.seed)])
    late = a.history["t"] >= 4.0
    commanded = np.degrees(a.history["phi"] - b.history["phi"])[late].mean(axis=0)
    true = np.degrees(a.history["phi_achieved"] - b.history["phi_achieved"])[late].mean(axis=0)
    assert np.all(np.abs(commanded - bias) < 0.3)                      # biases 0.6 .. 1.6 deg
    assert np.ptp(true) < 0.15                                          # alike ...
    assert np.sign(true.mean()) == -np.sign(bias.mean()) and abs(true.mean()) < abs(bias.mean())
