"""The project's own error types. Every expected failure (bad input, a trim that cannot be
found, a model that will not load) raises one of these so the CLI can print one clear line
instead of a traceback from deep inside numpy or JSBSim."""


class UavformError(Exception):
    """Base of every error the testbed raises on purpose."""


class InputError(UavformError):
    """A scenario or study file is unusable: names the file, the field and what was expected."""

    def __init__(self, file, field: str, expected: str):
        self.file = str(file)
        self.field = field
        self.expected = expected
        super().__init__(f"{self.file}: field '{field}': {expected}")


class AircraftLoadError(UavformError):
    """JSBSim could not load the aircraft (missing or malformed XML)."""

    status = "load_failure"  # the run status when this ends a run


class TrimError(UavformError):
    """JSBSim could not trim the requested steady state; the message carries JSBSim's reason."""

    status = "trim_failure"
