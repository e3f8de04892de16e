"""uavform: a flight testbed for formation guidance laws of fixed-wing UAVs, flown at three
fidelity levels (double integrator, point mass, JSBSim 6-DOF) on the same scenario and seed.

The public interface is what this module exports (``__all__``, documented in docs/api.md):

    load_scenario(path) -> Scenario         simulate(scenario, level, seed) -> Run
    compare(scenario, levels, seed) -> Comparison
    load_run(folder) -> Run                 load_study(path) -> Study
    run_study(study, out, ...) -> StudyResults

Everything else is the implementation and may change. The package reads as the data flow:

* ``config``    scenario and study files: schema, loading, validation, generators
* ``guidance``  what each UAV knows (links, navigation, sensing), wind, inverse map
* ``laws``      the formation laws (the paper's law (43) by default)
* ``plants``    the three levels behind one ``Plant`` interface; ``plants.jsbsim`` the 6-DOF
* ``sim``       the loop, metrics, run record, batches
* ``reporting`` figures, comparison and study reports, data sheets, replays
* ``cli``       the ``uavform`` command line
"""

from uavform.api import StudyResults, compare, run_study, simulate
from uavform.config.scenario import Scenario, load_scenario
from uavform.config.study import RunSpec, Study, load_study
from uavform.errors import InputError, UavformError
from uavform.levels import LEVELS
from uavform.sim.record import Comparison, Run, flatten_metrics, load_run

__version__ = "0.1.0"

__all__ = ["LEVELS", "Comparison", "InputError", "Run", "RunSpec", "Scenario", "Study", "StudyResults",
           "UavformError", "compare", "flatten_metrics", "load_run", "load_scenario", "load_study",
           "run_study", "simulate", "__version__"]
