"""A run's provenance: everything that decides its numbers besides the code of the loop
itself, and the fingerprint a batch keys its finished runs by.

The parts (each a small JSON-able record, all in ``metrics.json`` under ``provenance``):

* ``scenario_sha256``: the resolved scenario (every default filled), the level and the seed;
* ``law``: the law's class (``module:qualname``) and a digest of its source: its module's file
  and the modules of its own folder it imports (a user's helpers beside the law), or the
  class's source for a law without a file (defined in a notebook, ``__main__:Class``);
* ``airframe``: the 6-DOF airframe's name and a digest of every file of its folder (the XML,
  the engine, the autopilot system, the parameter file), whatever the level (the point-mass
  constants the scenario leaves unset follow the airframe);
* ``versions``: of uavform, numpy and jsbsim, and whether the compiled kernel is used.

A batch (:mod:`uavform.sim.batch`) computes the fingerprint of each run before flying and
records it with the run; a later batch in the same folder re-flies a run whose fingerprint
differs and says which part changed.
"""

from __future__ import annotations

import hashlib
import json
import os
from functools import lru_cache
from importlib import metadata
from pathlib import Path

import numpy

from uavform import __version__
from uavform.laws.base import DEFAULT_LAW, law_identity
from uavform.plants.jsbsim.properties import aircraft_root
from uavform.sim.compiled import available as compiled_available

PARTS = ("scenario_sha256", "law", "airframe", "versions")


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:16]


@lru_cache(maxsize=1)
def _library_versions() -> dict:
    def version(dist: str) -> str:
        try:
            return metadata.version(dist)
        except metadata.PackageNotFoundError:
            return "not installed"

    return {"uavform": __version__, "numpy": numpy.__version__, "jsbsim": version("jsbsim"),
            "numba": version("numba")}


def versions() -> dict:
    """The versions of the package and of the libraries whose numerics a run depends on, and
    whether the compiled kernel flies (asked each time: ``UAVFORM_COMPILED`` may change)."""
    libs = _library_versions()
    # the compiled kernel's last bits differ from numpy's (~1e-11 m): a batch resumed under the
    # other install flies its runs again rather than mixing the two in one table
    compiled = "numba " + libs["numba"] if compiled_available() is None else "off"
    return {"uavform": libs["uavform"], "numpy": libs["numpy"], "jsbsim": libs["jsbsim"], "compiled": compiled}


def _airframe_folder(name: str) -> Path:
    """The folder of a shipped airframe or an airframe folder (as ``plants.jsbsim.airframe``
    finds it, without importing JSBSim)."""
    path = Path(name)
    if os.sep in name or "/" in name or path.is_dir():
        return path
    return aircraft_root() / "aircraft" / name


def _folder_stamp(folder: Path) -> tuple:
    files = sorted(p for p in folder.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
    return tuple((str(p), p.stat().st_size, p.stat().st_mtime_ns) for p in files)


@lru_cache(maxsize=64)
def _folder_digest(folder: str, stamp: tuple) -> str:
    digest = hashlib.sha256()
    for path, _, _ in stamp:
        digest.update(str(Path(path).relative_to(folder)).encode() + b"\0" + Path(path).read_bytes() + b"\0")
    return digest.hexdigest()[:16]


def airframe_identity(name: str, params: dict | None = None) -> dict:
    """The airframe's name, its parameter overrides and a digest of its folder's files."""
    folder = _airframe_folder(name)
    if folder.is_dir():
        files = _folder_digest(str(folder), _folder_stamp(folder))
    else:   # an aircraft of JSBSim's library: the digest its generated copy is keyed by
        from uavform.airframes import foreign  # noqa: PLC0415 (start-up time: only for such an aircraft)

        source = foreign.source_folder(name)
        files = foreign.content_digest(source) if source is not None else "missing"
    return {"jsbsim": name, "params": dict(params or {}), "files_sha256": files}


def law_part(name: str) -> dict:
    """The law's class and the digest of its source (:func:`uavform.laws.base.law_identity`)."""
    return law_identity(name)


def scenario_digest(data: dict, level: str, seed: int) -> str:
    """The digest of a scenario as plain data, flown at ``level`` with ``seed``."""
    return _sha(json.dumps({"scenario": data, "level": level, "seed": seed}, sort_keys=True, default=str).encode())


def provenance(scenario, level: str, seed: int) -> dict:
    """The provenance parts of one run of ``scenario`` (a Scenario)."""
    af = scenario.airframe
    return {"scenario_sha256": scenario_digest(scenario.to_dict(), level, seed),
            "law": law_part(scenario.law.name),
            "airframe": airframe_identity(af.jsbsim, af.params),
            "versions": versions()}


def spec_provenance(data: dict, level: str, seed: int, law_cache: dict | None = None,
                    scenario_sha256: str | None = None) -> dict:
    """The provenance parts of a run given as a scenario dict (a study's expanded run, as
    validated at load). ``law_cache``: the law parts (by law name), the airframe identities (by
    airframe and params) and the versions shared across the runs of one plan, each read from its files once: a
    10,000-run study's plan would otherwise walk the airframe's folder 10,000 times.
    ``scenario_sha256``: :func:`scenario_digest` of the run when known (a study's
    ``RunSpec.digest()`` is the same digest)."""
    law = data.get("law") or {}
    name = law.get("name", DEFAULT_LAW)
    cache = {} if law_cache is None else law_cache
    if name not in cache:
        cache[name] = law_part(name)
    af = data.get("airframe") or {}
    key = ("airframe", af.get("jsbsim", "uav20"), json.dumps(af.get("params"), sort_keys=True, default=str))
    if key not in cache:
        cache[key] = airframe_identity(key[1], af.get("params"))
    if "versions" not in cache:  # asked once per plan (whether numba imports: a file system search)
        cache["versions"] = versions()
    if scenario_sha256 is None:
        scenario_sha256 = scenario_digest(data, level, seed)
    return {"scenario_sha256": scenario_sha256, "law": cache[name],
            "airframe": cache[key], "versions": cache["versions"]}


def fingerprint(parts: dict) -> str:
    """The fingerprint of a run's provenance parts."""
    return _sha(json.dumps({k: parts[k] for k in PARTS}, sort_keys=True).encode())


def changed_parts(old: dict | None, new: dict) -> list[str]:
    """Which parts differ between two provenances, in words (``old`` None: none recorded)."""
    if not old:
        return ["no fingerprint recorded"]
    words = []
    for key, word in (("scenario_sha256", "scenario"), ("law", "law source"), ("airframe", "airframe files"),
                      ("versions", "versions")):
        if old.get(key) != new.get(key):
            if key == "law" and isinstance(old.get(key), dict) and old[key].get("class") != new[key].get("class"):
                word = "law class"
            elif key == "versions" and isinstance(old.get(key), dict):
                diff = [f"{lib} {old[key].get(lib)} -> {v}" for lib, v in new[key].items() if old[key].get(lib) != v]
                word = "versions (" + ", ".join(diff) + ")"
            words.append(word)
    return words
