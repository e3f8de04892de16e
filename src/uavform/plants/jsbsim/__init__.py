"""The 6-DOF level: the property catalog (every JSBSim property used, with its SI unit and
conversion: the one unit boundary), the JSBSim airframe wrapper, the inner-loop autopilots'
interface, trim against the inverse map, the step-response tests, and the plant that flies
one airframe per UAV."""
