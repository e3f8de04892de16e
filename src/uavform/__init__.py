"""uavform: a flight testbed for formation guidance laws of fixed-wing UAVs, flown at three
fidelity levels (double integrator, point mass, JSBSim 6-DOF) on the same scenario and seed.

The package reads as the data flow:

* ``config``    scenario and study files: schema, loading, validation, generators
* ``guidance``  what each UAV knows (links, navigation, sensing), wind, inverse map
* ``laws``      the formation laws (the paper's law (43) by default)
* ``plants``    the three levels behind one ``Plant`` interface; ``plants.jsbsim`` the 6-DOF
* ``sim``       the loop, metrics, run record, batches
* ``reporting`` figures, comparison and study reports, data sheets, replays
* ``cli``       the ``uavform`` command line
"""

from uavform.config.scenario import Scenario, load_scenario
from uavform.sim.loop import RunResult, simulate

__version__ = "0.1.0"

__all__ = ["RunResult", "Scenario", "load_scenario", "simulate", "__version__"]
