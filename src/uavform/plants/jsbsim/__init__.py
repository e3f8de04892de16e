"""The 6-DOF level: the JSBSim airframe wrapper (the unit boundary), the inner-loop
autopilots' interface, trim against the inverse map, the step-response tests, and the plant
that flies one airframe per UAV."""
