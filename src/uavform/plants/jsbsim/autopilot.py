"""Python side of the uav20 inner-loop autopilots (``aircraft/uav20/Systems/autopilot.xml``).

The loops themselves run inside JSBSim at the FDM rate; this class only writes the three
commands of the paper's point-mass model (4) and reads back what the airframe achieved, through
cached property nodes (it is called every guidance tick for every aircraft).

What is tracked:

* load factor ``n_g = (L + T sin(alpha)) / (m g)``: every non-gravitational force normal to
  the velocity in the symmetric plane, aero and thrust. That is the ``n`` of (4) that turns
  the flight path (``gamma_dot = g (n cos(phi) - cos(gamma)) / V``). It differs from
  ``L / (m g)`` (the ``n`` of the drag (66), :attr:`AirframeState.load_factor`) by
  ``T sin(alpha) / (m g)``, up to about 0.02 at 40 m/s.
* bank ``phi``: the wind-axis bank ``mu``, the rotation about the air-relative velocity, which
  is the phi of (4). The Euler roll angle ``attitude/phi-rad`` differs from it when
  ``gamma != 0`` or ``beta != 0``.
* thrust ``T``: engine thrust, along the body x axis (the paper's is along the velocity; the
  difference is ``T (1 - cos(alpha))``, below 0.5 % for |alpha| < 6 deg). It follows the
  command through the motor's 0.3 s spool lag, deliberately not compensated.

Sensors: the loops feed back what they measure, ``ap/sensed/*`` in JSBSim, the true attitude,
rates, air data and load factor plus the errors :meth:`Autopilot.set_sensor_noise` sets (white
Gaussian noise drawn at every JSBSim step from the FDM's own generator, seeded through
``simulation/randomseed``; a constant roll/pitch bias per aircraft). :meth:`Autopilot.achieved`
is always the truth; :meth:`Autopilot.measured` is what the loops saw.

Limits: the loops clip their commands to ``ap/limit/*``, which :meth:`Autopilot.set_limits`
sets from the scenario's ``limits`` before the trim (the XML's defaults are the paper's, for
JSBSim used on its own). There is no other copy of the limits at the 6-DOF level.
"""

from __future__ import annotations

import numpy as np

from uavform.guidance.inverse_map import ControlLimits
from uavform.guidance.sensing import SensorNoise
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe


def wind_axis_bank(alpha, beta, theta, phi):
    """The wind-axis bank mu [rad] from the Euler pitch and roll and the aerodynamic angles
    (floats or arrays): the body-axis down vector rotated by alpha and beta into wind axes is
    (-sin gamma, sin mu cos gamma, cos mu cos gamma). The autopilot XML computes the same
    from its sensed values (``ap/bank-measured-rad``)."""
    sa, ca, sb, cb = np.sin(alpha), np.cos(alpha), np.sin(beta), np.cos(beta)
    st, ct, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
    sin_mu_cos_gamma = ca * sb * st + cb * sp * ct - sa * sb * cp * ct
    cos_mu_cos_gamma = sa * st + ca * cp * ct
    return np.arctan2(sin_mu_cos_gamma, cos_mu_cos_gamma)


ARRAY_ROWS = 12  # from this many rows on, the products as array operations: a call per product pays off


def wind_axis_bank_of_rows(angles: np.ndarray) -> np.ndarray:
    """:func:`wind_axis_bank` of the rows of ``angles`` (n, 4): alpha, beta, theta, phi. One
    sine and one cosine call for all four columns, the products on plain floats (a handful
    per row, where numpy would pay a call per product; from ``ARRAY_ROWS`` rows on, on the
    columns as arrays): the same floats as the arrays."""
    angles = np.ascontiguousarray(angles)  # a block of columns: sin and cos at half the cost of strided
    if len(angles) >= ARRAY_ROWS:
        (sa, sb, st, sp), (ca, cb, ct, cp) = np.sin(angles).T, np.cos(angles).T
        return np.arctan2(ca * sb * st + cb * sp * ct - sa * sb * cp * ct, sa * st + ca * cp * ct)
    sin_mu_cos_gamma, cos_mu_cos_gamma = [], []
    for (sa, sb, st, sp), (ca, cb, ct, cp) in zip(np.sin(angles).tolist(), np.cos(angles).tolist()):
        sin_mu_cos_gamma.append(ca * sb * st + cb * sp * ct - sa * sb * cp * ct)
        cos_mu_cos_gamma.append(sa * st + ca * cp * ct)
    return np.arctan2(sin_mu_cos_gamma, cos_mu_cos_gamma)


class Autopilot:
    """The inner loops of one :class:`~uavform.plants.jsbsim.airframe.Airframe`.

    Use: ``airframe.trim(...)`` (autopilot disengaged), then :meth:`engage`, then
    :meth:`command` / :meth:`achieved` around ``airframe.step()``.
    """

    def __init__(self, airframe: Airframe):
        self.airframe = airframe
        nodes = airframe.properties
        self._engage = nodes.setter(props.AP_ENGAGE)
        self._engaged = nodes.getter(props.AP_ENGAGE)
        # called every guidance tick for every aircraft: bound setters and getters
        self._set_ng = nodes.setter(props.AP_NG_CMD)
        self._set_bank = nodes.setter(props.AP_BANK_CMD)
        self._set_thrust = nodes.setter(props.AP_THRUST_CMD)
        self._ng = nodes.getter(props.AP_NG_ACHIEVED)
        self._thrust = nodes.getter(props.AP_THRUST_ACHIEVED)
        self._angles = [nodes.getter(p) for p in (props.ALPHA, props.BETA, props.THETA, props.PHI)]
        self._ng_measured = nodes.getter(props.AP_NG_MEASURED)
        self._bank_measured = nodes.getter(props.AP_BANK_MEASURED)
        self._integrators = [nodes.setter(p) for p in props.AP_INTEGRATORS]

    @property
    def engaged(self) -> bool:
        """True while the autopilot flies the airframe."""
        return self._engaged() >= 0.5

    def set_limits(self, limits: ControlLimits) -> None:
        """Clip the commands to ``limits`` from now on (set them before the trim: the loops
        are disengaged then, so nothing is clipped while JSBSim trims)."""
        set_ = self.airframe.set
        set_(props.AP_LIMIT_NG_MIN, limits.n_g_min)
        set_(props.AP_LIMIT_NG_MAX, limits.n_g_max)
        set_(props.AP_LIMIT_BANK_MAX, limits.bank_max_rad)
        set_(props.AP_LIMIT_THRUST_MIN, limits.thrust_min_n)
        set_(props.AP_LIMIT_THRUST_MAX, limits.thrust_max_n)

    def limits(self) -> ControlLimits:
        """The limits the loops clip to now."""
        get = self.airframe.get
        return ControlLimits(thrust_max_n=get(props.AP_LIMIT_THRUST_MAX), thrust_min_n=get(props.AP_LIMIT_THRUST_MIN),
                             n_g_min=get(props.AP_LIMIT_NG_MIN), n_g_max=get(props.AP_LIMIT_NG_MAX),
                             bank_max_rad=get(props.AP_LIMIT_BANK_MAX))

    def engage(self) -> tuple[float, float, float]:
        """Hand the airframe to the autopilot without a bump: commands = the current (trimmed)
        load factor, bank and thrust, integrators at zero (the trim commands already hold the
        trimmed surface positions; the elevator feed-forward latches its reference in JSBSim
        while disengaged).
        Returns the commands it engaged with."""
        n_g, phi, thrust = self.achieved()
        self.command(n_g, phi, thrust)
        for reset in self._integrators:
            reset(0.0)
        self._engage(1.0)
        return n_g, phi, thrust

    def disengage(self) -> None:
        """Surfaces back to the pilot/trim commands; integrators reset."""
        self._engage(0.0)

    def command(self, n_g: float, phi_rad: float, thrust_n: float) -> None:
        """Set the commands (load factor [g], bank about the velocity [rad], thrust [N]).
        Out-of-range values are clipped inside JSBSim to the limits of :meth:`set_limits`."""
        self._set_ng(n_g)
        self._set_bank(phi_rad)
        self._set_thrust(thrust_n)

    def command_setters(self):
        """The three writers of :meth:`command` (load factor, bank, thrust), for a caller that
        commands at every tick."""
        return self._set_ng, self._set_bank, self._set_thrust

    def set_sensor_noise(self, noise: SensorNoise) -> None:
        """Measure through ``noise`` from now on (the noise draws restart from its seed)."""
        set_ = self.airframe.set
        set_(props.FCS_RANDOM_SEED, float(noise.seed))
        set_(props.AP_SENSOR_ATTITUDE_SIGMA, noise.attitude_sigma_rad)
        set_(props.AP_SENSOR_PHI_BIAS, noise.phi_bias_rad)
        set_(props.AP_SENSOR_THETA_BIAS, noise.theta_bias_rad)
        set_(props.AP_SENSOR_RATE_SIGMA, noise.rate_sigma_rps)
        set_(props.AP_SENSOR_AIRDATA_SIGMA, noise.airdata_sigma_rad)
        set_(props.AP_SENSOR_AIRSPEED_SIGMA, noise.airspeed_sigma_mps)
        set_(props.AP_SENSOR_NG_SIGMA, noise.load_factor_sigma_g)

    def achieved(self) -> tuple[float, float, float]:
        """(n_g, phi_rad, thrust_n) as defined in the module docstring, from the last step:
        the true values, whatever the sensors."""
        bank = float(wind_axis_bank(*(read() for read in self._angles)))
        return self._ng(), bank, self._thrust()

    def measured(self) -> tuple[float, float]:
        """(n_g, phi_rad) as the loops measured them at the last step."""
        return self._ng_measured(), self._bank_measured()
