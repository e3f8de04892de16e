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
"""

from __future__ import annotations

import math

import numpy as np

from uavform.plants.jsbsim.airframe import Airframe
from uavform.guidance.sensing import SensorNoise
from uavform.plants.jsbsim.units import M_TO_FT

NG_LIMITS = (-1.5, 2.0)                 # the paper's Section V limits; also clipped in the XML
BANK_LIMIT_RAD = math.radians(80.0)
THRUST_MAX_N = 125.0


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


class Autopilot:
    """The inner loops of one :class:`~uavform.plants.jsbsim.airframe.Airframe`.

    Use: ``airframe.trim(...)`` (autopilot disengaged), then :meth:`engage`, then
    :meth:`command` / :meth:`achieved` around ``airframe.step()``.
    """

    def __init__(self, airframe: Airframe):
        self.airframe = airframe
        node = airframe.node
        self._engage = node("ap/engage")
        self._ng_cmd = node("ap/ng-cmd")
        self._bank_cmd = node("ap/bank-cmd-rad")
        self._thrust_cmd = node("ap/thrust-cmd-n")
        self._ng = node("ap/ng-achieved")
        self._thrust = node("ap/thrust-achieved-n")
        self._angles = [node(name) for name in ("aero/alpha-rad", "aero/beta-rad",
                                                 "attitude/theta-rad", "attitude/phi-rad")]
        self._ng_measured = node("ap/ng-measured")
        self._bank_measured = node("ap/bank-measured-rad")
        self._integrators = [node(f"{name}/initial-integrator-value")
                             for name in ("ap/ng-pi", "ap/bank-i", "ap/beta-pi")]

    @property
    def engaged(self) -> bool:
        return self._engage.get_double_value() >= 0.5

    def engage(self) -> tuple[float, float, float]:
        """Hand the airframe to the autopilot without a bump: commands = the current (trimmed)
        load factor, bank and thrust, integrators at zero (the trim commands already hold the
        trimmed surface positions; the elevator feed-forward latches its reference in JSBSim
        while disengaged).
        Returns the commands it engaged with."""
        n_g, phi, thrust = self.achieved()
        self.command(n_g, phi, thrust)
        for integrator in self._integrators:
            integrator.set_double_value(0.0)
        self._engage.set_double_value(1.0)
        return n_g, phi, thrust

    def disengage(self) -> None:
        """Surfaces back to the pilot/trim commands; integrators reset."""
        self._engage.set_double_value(0.0)

    def command(self, n_g: float, phi_rad: float, thrust_n: float) -> None:
        """Set the commands (load factor [g], bank about the velocity [rad], thrust [N]).
        Out-of-range values are clipped to the paper's limits inside JSBSim."""
        self._ng_cmd.set_double_value(n_g)
        self._bank_cmd.set_double_value(phi_rad)
        self._thrust_cmd.set_double_value(thrust_n)

    def set_sensor_noise(self, noise: SensorNoise) -> None:
        """Measure through ``noise`` from now on (the noise draws restart from its seed)."""
        set_ = self.airframe.set
        set_("simulation/randomseed", float(noise.seed))
        set_("ap/sensor/attitude-sigma-rad", noise.attitude_sigma_rad)
        set_("ap/sensor/phi-bias-rad", noise.phi_bias_rad)
        set_("ap/sensor/theta-bias-rad", noise.theta_bias_rad)
        set_("ap/sensor/rate-sigma-rps", noise.rate_sigma_rps)
        set_("ap/sensor/airdata-sigma-rad", noise.airdata_sigma_rad)
        set_("ap/sensor/airspeed-sigma-fps", noise.airspeed_sigma_mps * M_TO_FT)
        set_("ap/sensor/ng-sigma", noise.load_factor_sigma_g)

    def achieved(self) -> tuple[float, float, float]:
        """(n_g, phi_rad, thrust_n) as defined in the module docstring, from the last step:
        the true values, whatever the sensors."""
        bank = float(wind_axis_bank(*(a.get_double_value() for a in self._angles)))
        return self._ng.get_double_value(), bank, self._thrust.get_double_value()

    def measured(self) -> tuple[float, float]:
        """(n_g, phi_rad) as the loops measured them at the last step."""
        return self._ng_measured.get_double_value(), self._bank_measured.get_double_value()
