"""One step from a loaded scenario to a resolved, frozen run setup: :func:`resolve`.

A scenario (``uavform.config``) is pure data: names and numbers. Resolving it looks up what
those names mean, once per run (and once for all the levels of a comparison, which share it):

* the law: its class and its validated params (``law:``);
* the airframe: its folder, fitted polar and point-mass constants, its declared envelope,
  against which the limits are checked (``airframe:``, ``limits:``), and its roll-in time;
* the control limits, the object geometry, the seed of the random streams.

Everything downstream takes the :class:`RunSetup` or the narrow part it needs: a law its
:class:`~uavform.laws.context.LawContext`, a plant its :class:`~uavform.plants.spec.PlantSpec`.
A name that cannot be resolved is an :class:`~uavform.errors.InputError` naming the file and
the field, as for any other bad value.
"""

from __future__ import annotations

import dataclasses
import json
import math
import types
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

from uavform import streams
from uavform.config import scenario as config
from uavform.config.constants import ControlLimits
from uavform.config.scenario import Scenario
from uavform.errors import AircraftLoadError, InputError
from uavform.geometry import ObjectGeometry
from uavform.laws import base as law_base
from uavform.laws.context import LawContext
from uavform.laws.escape import roll_in_for
from uavform.levels import level_names
from uavform.plants.spec import PlantSpec, ResolvedAirframe, check_airframe, check_uav_airframes


@dataclass(frozen=True)
class ResolvedLaw:
    """A scenario's law resolved: its name as the scenario gives it, its class, its validated params."""

    name: str
    cls: type
    params: object  # the law's validated Params model, or a plain dict for a class without one

    def record(self) -> dict:
        """The law's name and params (every default filled), as every run records them."""
        return {"name": self.name, "params": law_base.params_record(self.params)}

    def build(self, context: LawContext):
        """A fresh instance of the law for one run (a constructor that raises: a LawError)."""
        return law_base.construct_law(self.name, self.cls, context, self.params)


def resolve_law(scenario: Scenario, source="<scenario>") -> ResolvedLaw:
    """The scenario's ``law`` section resolved (InputError at ``law.name`` / ``law.params.*``)."""
    cls = law_base.get_law(scenario.law.name, source)
    return ResolvedLaw(scenario.law.name, cls, law_base.validate_params(cls, scenario.law.params, source))


@dataclass(frozen=True, eq=False)
class RunSetup:
    """A scenario resolved for one run at one level with one seed; frozen. Its parts are
    computed on first use and kept (the airframe's polar, its roll-in time), and
    :meth:`at_level` shares them between the levels of a comparison."""

    scenario: Scenario
    level: str
    seed: int
    law: ResolvedLaw
    airframe: ResolvedAirframe
    limits: ControlLimits
    source: str = "<scenario>"
    # a mixed formation: each UAV's resolved airframe (None: every UAV flies ``airframe``)
    uav_airframes: tuple | None = None

    @property
    def dt(self) -> float:
        """The guidance period, s."""
        return 1.0 / self.scenario.timing.guidance_rate_hz

    @property
    def n_ticks(self) -> int:
        """Guidance ticks of a run that flies its whole duration (both ends included)."""
        t = self.scenario.timing
        return int(round(t.duration_s * t.guidance_rate_hz)) + 1

    @cached_property
    def geometry(self) -> ObjectGeometry:
        """The objects (the UAVs, then the obstacles) and their radii, for readers of the setup
        (each run's guidance builds its own: it keeps scratch buffers)."""
        return ObjectGeometry(self.scenario)

    def roll_in_s(self) -> float:
        """The airframe's roll-in time at this level, s (0 for the idealized plants)."""
        return self.airframe.roll_in_s(self.level, lambda level: roll_in_for(self.scenario, level))

    @cached_property
    def law_context(self) -> LawContext:
        """What the law is built with."""
        uav_roll_in = None
        if self.uav_airframes is not None:
            sc = self.scenario

            def uav_roll_in(i: int) -> float:  # each airframe measured once, kept on it
                limits = sc.uav_limits(i)
                return self.uav_airframes[i].roll_in_s(
                    self.level, lambda level: roll_in_for(sc.as_flown_by(i), level),
                    None if limits == sc.limits else limits.to_control_limits())
        return LawContext.of(self.scenario, self.airframe.constants, self.level, self.roll_in_s,
                             self.uav_constants(), self.uav_limits(), uav_roll_in)

    @cached_property
    def plant_spec(self) -> PlantSpec:
        """What the level's plant is built from."""
        return PlantSpec.of(self.scenario, self.level, self.airframe, self.uav_airframes)

    def uav_constants(self) -> tuple | None:
        """A mixed formation's point-mass constants, one per UAV (None: the scenario's for all)."""
        return None if self.uav_airframes is None else tuple(a.constants for a in self.uav_airframes)

    def uav_limits(self) -> tuple | None:
        """A mixed formation's control limits, one per UAV (None: the scenario's for all)."""
        if not self.scenario.mixed:
            return None
        return tuple(self.scenario.uav_limits(i).to_control_limits() for i in range(self.scenario.n_uav))

    def seed_sequence(self, purpose: str, *keys: int):
        """The run's random stream for ``purpose`` (see :mod:`uavform.streams`)."""
        return streams.seed_sequence(purpose, self.seed, *keys)

    def at_level(self, level: str) -> "RunSetup":
        """The same resolution at another level (the law and the airframe shared)."""
        return self if level == self.level else dataclasses.replace(self, level=_level(level))

    def with_seed(self, seed: int) -> "RunSetup":
        """The same resolution with another seed."""
        return self if seed == self.seed else dataclasses.replace(self, seed=seed)


def _level(level: str) -> str:
    names = level_names()
    if level not in names:
        raise ValueError(f"unknown level {level!r}; expected one of {', '.join(names)}")
    return level


def follow_airframe_limits(scenario: Scenario, source="<scenario>") -> Scenario:
    """``scenario`` with the limits it leaves unset taken from its airframe's declared envelope
    when that is a foreign JSBSim aircraft (:mod:`uavform.airframes.foreign`: n from its
    category, bank, thrust from its level-trim sweep); the paper's defaults stay for the
    shipped airframes, whose scenarios and pinned histories were made with them."""
    unset = set(config.Limits.model_fields) - scenario.limits.model_fields_set
    af = scenario.airframe
    if not unset or af.jsbsim == "uav20" or af.params:
        return scenario
    from uavform.airframes import foreign  # noqa: PLC0415 (start-up time: only for another airframe)
    from uavform.plants.jsbsim.properties import declared_envelope  # noqa: PLC0415 (start-up time: only for another airframe)

    try:
        if foreign.source_folder(af.jsbsim) is None:
            return scenario
        env = declared_envelope(foreign.resolve_folder(af.jsbsim))
    except AircraftLoadError as exc:
        raise InputError(source, "airframe.jsbsim", f"an aircraft the testbed can fly; refused: {exc} "
                                                    f"(got {af.jsbsim!r})") from None
    own = {"n_g_max": env.n_g_max, "n_g_min": env.n_g_min, "bank_max_deg": math.floor(env.bank_max_deg * 10) / 10,
           "thrust_max_n": math.floor(env.thrust_max_n)}
    values = {**scenario.limits.model_dump(), **{k: v for k, v in own.items() if k in unset}}
    limits = config.Limits.model_validate(values)
    if isinstance(scenario, Scenario):
        return scenario.model_copy(update={"limits": limits})
    return types.SimpleNamespace(**{**vars(scenario), "limits": limits})   # a study run's checked parts


def resolve(scenario: Scenario, level: str = "point-mass", seed: int | None = None,
            source="<scenario>") -> RunSetup:
    """The :class:`RunSetup` of ``scenario`` at ``level`` with ``seed`` (default the scenario's).
    Raises InputError (naming ``source`` and the field) for a law or an airframe that cannot
    be resolved, or limits beyond what the airframe declares. Limits left unset follow a
    foreign airframe (:func:`follow_airframe_limits`)."""
    scenario = follow_airframe_limits(scenario, source)
    law = resolve_law(scenario, source)
    airframe = check_airframe(scenario, source)
    uav_airframes = check_uav_airframes(scenario, source, airframe)
    return RunSetup(scenario=scenario, level=_level(level), seed=scenario.seed if seed is None else seed,
                    law=law, airframe=airframe, limits=scenario.limits.to_control_limits(), source=str(source),
                    uav_airframes=uav_airframes)


def check(scenario: Scenario, source="<scenario>") -> None:
    """Raise InputError if ``scenario`` cannot be resolved (its law, its airframe, its limits)."""
    resolve_law(scenario, source)
    followed = follow_airframe_limits(scenario, source)
    check_airframe(followed, source)
    check_uav_airframes(scenario, source)


def load_scenario(path) -> Scenario:
    """Load and validate a scenario file as :func:`uavform.config.scenario.load_scenario` does,
    and check that it resolves (its law exists and takes its params, its airframe exists and
    declares the limits): every error an InputError naming the file and the field."""
    sc = follow_airframe_limits(config.load_scenario(path), Path(path))
    check(sc, Path(path))
    return sc


def load_study(path):
    """Load a study file as :func:`uavform.config.study.load_study` does, and check that every
    run resolves (its law and params, its airframe and limits): an InputError naming the study
    file, the field and the first run that does not, before any run is flown."""
    from uavform.config import study as config_study  # noqa: PLC0415 (start-up time: only for studies)

    study = config_study.load_study(path)
    checked = set()
    for run in study.runs:
        data = run.scenario
        sections = {name: data.get(name, {}) for name in ("law", "airframe", "limits")}
        key = json.dumps(sections, sort_keys=True, default=str)
        if key in checked:  # the law, airframe and limits are what resolving reads
            continue
        checked.add(key)
        parts = types.SimpleNamespace(law=config.LawSection.model_validate(sections["law"]),
                                      airframe=config.Airframe.model_validate(sections["airframe"]),
                                      limits=config.Limits.model_validate(sections["limits"]))
        try:
            check(parts, Path(path))
        except InputError as exc:
            raise InputError(Path(path), _stated_at(path, exc.field), f"{exc.expected} [run {run.run_id}]") from None
    return study


def _stated_at(path, field: str) -> str:
    """Where in the study file ``field`` (a scenario field) is given: under ``grid`` or
    ``overrides`` (as a dotted key or nested), else the scenario field as it is (its base)."""
    raw = config.load_yaml(Path(path)) if Path(path).is_file() else None
    if not isinstance(raw, dict):
        return field
    for section in ("grid", "overrides"):
        given = raw.get(section)
        if isinstance(given, dict):
            for key in given:
                if isinstance(key, str) and (field == key or field.startswith(f"{key}.")):
                    return f"{section}.{field}"
            node = given
            for part in field.split("."):
                node = node.get(part) if isinstance(node, dict) else None
            if node is not None:
                return f"{section}.{field}"
    return field


def load_setup(path, level: str = "point-mass", seed: int | None = None) -> RunSetup:
    """A scenario file loaded and resolved in one step (its errors naming the file)."""
    return resolve(config.load_scenario(path), level, seed, Path(path))


__all__ = ["ResolvedLaw", "RunSetup", "check", "load_scenario", "load_setup", "load_study", "resolve", "resolve_law"]
