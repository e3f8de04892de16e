"""Replay export: a run (a run folder, or a run record in memory) as a Tacview ACMI 2.2 text
recording, and a small parser.

Frame mapping. The local frame (x north, y east, h up, metres) is laid on the airframe's
planet, a sphere of radius R = 6378137 m (uav20.xml), around the reference point
(lat0, lon0), by default (0, 0), the JSBSim plant's origin, so a jsbsim run's
coordinates are the geocentric ones JSBSim flew:

    lat = lat0 + x / R,   lon = lon0 + y / (R cos lat0)   (radians),   alt = h

The map is exact to invert, which is what the round trip checks. Tacview draws the
recording on its own ellipsoidal Earth; over a formation's few kilometres the difference
is a uniform stretch of well under 1 %, irrelevant for viewing. As ACMI 2.x allows,
T's longitude and latitude are written as offsets from ReferenceLongitude/Latitude.

Attitude: Roll (positive right wing down) and Pitch (nose up) are JSBSim's Euler angles
``euler_phi`` and ``theta`` when the history has them (the jsbsim level), else the
commanded bank ``phi`` and the flight-path angle ``gamma``; Yaw is the course ``chi``
in degrees clockwise from north, in [0, 360).

Objects (ids are hexadecimal in ACMI): UAV i of the run is 0x1000 + i, UAV i of the
ghost run 0x2000 + i, obstacle k (1-based) 0x3000 + k. The run's UAVs are Blue, the
ghost's Orange, obstacles Red ``Ground+Static+Building`` with ``Radius`` r_k, all present
from t = 0. Frames are the guidance ticks (every ``stride``-th, and always the last).
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from uavform.sim import atomic
from uavform.errors import InputError
from uavform.sim.record import Run, load_run

EARTH_RADIUS_M = 6378137.0  # uav20.xml's planet: 20925646.32546 ft
REFERENCE_TIME = "2013-09-01T00:00:00Z"  # fixed, so the same run exports byte for byte the same
RUN_ID_BASE, GHOST_ID_BASE, OBSTACLE_ID_BASE = 0x1000, 0x2000, 0x3000
RUN_COLOR, GHOST_COLOR, OBSTACLE_COLOR = "Blue", "Orange", "Red"
LONLAT_PLACES, ALT_PLACES, ANGLE_PLACES = 9, 3, 6  # 1e-9 deg ~ 0.1 mm on the sphere


def local_to_lonlat(p, ref_lat_deg: float = 0.0, ref_lon_deg: float = 0.0):
    """(..., 3) local x, y, h in metres -> (lon, lat, alt) in degrees, degrees, metres."""
    p = np.asarray(p, dtype=float)
    lat = ref_lat_deg + np.degrees(p[..., 0] / EARTH_RADIUS_M)
    lon = ref_lon_deg + np.degrees(p[..., 1] / (EARTH_RADIUS_M * math.cos(math.radians(ref_lat_deg))))
    return lon, lat, p[..., 2]


def lonlat_to_local(lon, lat, alt, ref_lat_deg: float = 0.0, ref_lon_deg: float = 0.0) -> np.ndarray:
    """The inverse of ``local_to_lonlat``: (..., 3) local x, y, h in metres."""
    x = np.radians(np.asarray(lat, dtype=float) - ref_lat_deg) * EARTH_RADIUS_M
    y = np.radians(np.asarray(lon, dtype=float) - ref_lon_deg) * EARTH_RADIUS_M * math.cos(math.radians(ref_lat_deg))
    return np.stack([x, y, np.asarray(alt, dtype=float)], axis=-1)


def _num(value: float, places: int) -> str:
    s = f"{value:.{places}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s == "-0" else s


def _escape(text: str) -> str:
    """A property value: commas separate properties, so they are escaped; one line only."""
    return " ".join(str(text).split()).replace(",", "\\,")


class _Run:
    """What the export needs from a run: its record (a :class:`~uavform.sim.record.Run`, or
    read from a run folder) and the UAV ids checked against the ACMI id blocks."""

    def __init__(self, run):
        source = f"scenario {run.scenario.name!r} ({run.level})" if isinstance(run, Run) else run
        if not isinstance(run, Run):
            run = load_run(run)
        self.hist = run.history
        self.metrics = run.metrics
        self.scenario = run.scenario
        self.level = run.level
        self.uav_ids = run.uav_ids
        too_big = [i for i in self.uav_ids if i >= GHOST_ID_BASE - RUN_ID_BASE]
        if too_big:
            raise InputError(source, "uavs", f"UAV ids below {GHOST_ID_BASE - RUN_ID_BASE} for the ACMI ids "
                                             f"(got {too_big[0]})")

    def attitude_deg(self):
        """(K, n) roll, pitch and yaw (not yet wrapped to [0, 360)) in degrees."""
        h = self.hist
        roll, pitch = (h["euler_phi"], h["theta"]) if "euler_phi" in h and "theta" in h else (h["phi"], h["gamma"])
        return np.degrees(roll), np.degrees(pitch), np.degrees(h["chi"])


_TRAILING_ZEROS = re.compile(r"(\.\d*[1-9])0+(?=[|,\n]|$)")
_ZERO_FRACTION = re.compile(r"\.0+(?=[|,\n]|$)")


def _strip_zeros(text: str) -> str:
    """Drop the trailing zeros of fixed-point numbers in sample lines (a third of the file)."""
    return _ZERO_FRACTION.sub("", _TRAILING_ZEROS.sub(r"\1", text))


def _frames(run: _Run, id_base: int, stride: int, ref: tuple[float, float], out: dict) -> None:
    """Add ``run``'s sample lines (T, and TAS, AOA, AOS where the history has them) to
    ``out``: frame time text -> (time, lines)."""
    h = run.hist
    n_ticks = len(h["t"])
    ticks = sorted(set(range(0, n_ticks, stride)) | ({n_ticks - 1} if n_ticks else set()))
    lon, lat, alt = local_to_lonlat(h["p"], *ref)
    roll, pitch, yaw = run.attitude_deg()
    # T holds offsets from the reference; rounding first (and + 0.0) keeps "-0" out of the file
    columns = [(lon - ref[1], LONLAT_PLACES), (lat - ref[0], LONLAT_PLACES), (alt, ALT_PLACES),
               (roll, ANGLE_PLACES), (pitch, ANGLE_PLACES), (np.mod(np.round(yaw, ANGLE_PLACES), 360.0), ANGLE_PLACES)]
    fmt = "%x,T=" + "|".join(f"%.{d}f" for _, d in columns)
    extras = [(name, h[key] if name == "TAS" else np.degrees(h[key]))
              for name, key in (("TAS", "airspeed_mps"), ("AOA", "alpha"), ("AOS", "beta")) if key in h]
    fmt_extras = fmt + "".join(f",{name}=%.3f" for name, _ in extras)
    values = np.stack([np.round(c, d) + 0.0 for c, d in columns] + [np.round(c, 3) + 0.0 for _, c in extras], axis=-1)
    finite = np.isfinite(values)
    all_finite, t_finite = finite.all(axis=-1).tolist(), finite[..., :6].all(axis=-1).tolist()
    ids = [id_base + u for u in run.uav_ids]
    for k in ticks:
        lines = []
        for i, oid in enumerate(ids):
            if all_finite[k][i]:
                lines.append(fmt_extras % (oid, *values[k, i].tolist()))
            elif t_finite[k][i]:
                lines.append(fmt % (oid, *values[k, i, :6].tolist()))
            # else: a non-finite state ends the run; Tacview keeps the last good sample
        if lines:
            t = float(h["t"][k])
            out.setdefault(_num(t, 6), (t, []))[1].append(_strip_zeros("\n".join(lines)))


def _end_event(run: _Run, label: str) -> tuple[float, str] | None:
    """A bookmark where a run ended early (collision, fault), with the reason."""
    m = run.metrics
    if m.get("status", "ok") == "ok" or not len(run.hist["t"]):
        return None
    reason = f" ({m['status_reason']})" if m.get("status_reason") else ""
    return float(m.get("end_time_s", run.hist["t"][-1])), f"0,Event=Bookmark|{_escape(label + ': ' + m['status'] + reason)}"


def export_acmi(run_dir, ghost_dir=None, stride: int = 1, ref_lat_deg: float = 0.0, ref_lon_deg: float = 0.0) -> str:
    """The ACMI text of run ``run_dir`` (a run folder or a :class:`~uavform.sim.record.Run`),
    with ``ghost_dir``'s UAVs (the same) as ghosts."""
    if stride < 1:
        raise ValueError(f"stride must be a positive number of ticks (got {stride})")
    run = _Run(run_dir)
    ghost = _Run(ghost_dir) if ghost_dir is not None else None
    ref = (ref_lat_deg, ref_lon_deg)
    name = run.scenario.name
    comments = (f"scenario {name}; level {run.level}; seed {run.metrics.get('seed')}; status {run.metrics.get('status')}"
                + (f"; ghosts: the {ghost.level} run of scenario {ghost.scenario.name} "
                   f"(status {ghost.metrics.get('status')})" if ghost else ""))
    lines = ["FileType=text/acmi/tacview", "FileVersion=2.2",
             f"0,ReferenceTime={REFERENCE_TIME}",
             f"0,ReferenceLongitude={_num(ref_lon_deg, LONLAT_PLACES)},ReferenceLatitude={_num(ref_lat_deg, LONLAT_PLACES)}",
             f"0,Title={_escape(f'uavform {name} ({run.level})')}",
             f"0,DataSource={_escape(f'uavform scenario {name}, level {run.level}')}",
             "0,DataRecorder=uavform",
             f"0,Comments={_escape(comments)}"]

    frames: dict[str, tuple[float, list[str]]] = {}
    _frames(run, RUN_ID_BASE, stride, ref, frames)
    if ghost:
        _frames(ghost, GHOST_ID_BASE, stride, ref, frames)
    first = frames.setdefault("0", (0.0, []))[1]
    # object definitions go at t = 0, ahead of the first samples
    defs = [f"{RUN_ID_BASE + u:x},Type=Air+FixedWing,Name=UAV {u},Pilot={_escape(run.level)},"
            f"Group=formation,Color={RUN_COLOR}" for u in run.uav_ids]
    if ghost:
        defs += [f"{GHOST_ID_BASE + u:x},Type=Air+FixedWing,Name={_escape(f'UAV {u} ({ghost.level})')},"
                 f"Pilot={_escape(ghost.level + ' ghost')},Group=ghost,Color={GHOST_COLOR}" for u in ghost.uav_ids]
    for k, obs in enumerate(run.scenario.obstacles, start=1):
        lon, lat, alt = local_to_lonlat(obs.center_m, *ref)
        defs.append(f"{OBSTACLE_ID_BASE + k:x},T={_num(float(lon) - ref_lon_deg, LONLAT_PLACES)}|"
                    f"{_num(float(lat) - ref_lat_deg, LONLAT_PLACES)}|{_num(float(alt), ALT_PLACES)},"
                    f"Type=Ground+Static+Building,Name=obstacle {k},Radius={_num(float(obs.radius_m), ALT_PLACES)},"
                    f"Color={OBSTACLE_COLOR}")
    first[:0] = defs
    ended = [_end_event(run, run.level)] + ([_end_event(ghost, f"{ghost.level} ghost")] if ghost else [])
    for event in ended:
        if event:
            frames.setdefault(_num(event[0], 6), (event[0], []))[1].append(event[1])

    for key, (_, frame_lines) in sorted(frames.items(), key=lambda item: item[1][0]):
        lines.append(f"#{key}")
        lines.extend(frame_lines)
    return "\n".join(lines) + "\n"


def write_acmi(out, run_dir, ghost_dir=None, stride: int = 1, force: bool = False) -> Path:
    """Export to file ``out`` atomically; an existing file is refused unless ``force``."""
    out = Path(out)
    if out.exists() and not force:
        raise atomic.OutputError(f"{out}: file exists (use --force to replace it)")
    text = export_acmi(run_dir, ghost_dir, stride)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic.write_text(out, text)
    return out


def write_compare_replay(folder, runs: dict) -> Path | None:
    """``folder/replay.acmi`` of a comparison (``runs``: level -> Run): the jsbsim run with
    the point-mass run as ghosts when both flew, else the point-mass run, else the double
    integrator's."""
    flown = [lvl for lvl in ("jsbsim", "point-mass", "double-integrator")
             if lvl in runs and len(runs[lvl].history["t"])]
    if not flown:
        return None
    ghost = runs["point-mass"] if flown[0] == "jsbsim" and "point-mass" in flown else None
    return write_acmi(Path(folder) / "replay.acmi", runs[flown[0]], ghost, force=True)


_UNESCAPED_COMMA = re.compile(r"(?<!\\),")


def parse_acmi(text: str) -> dict:
    """Parse ACMI 2.x text: ``{"header": {FileType, FileVersion}, "global": {object 0's
    properties}, "events": [(t, value)], "objects": {id: {"props": {...}, "T": [(t, fields)]}},
    "removed": {id: t}}``. Ids are lower-case hex strings; T fields are floats (None where
    never given), a field left empty repeating the object's previous value."""
    lines, pending = [], ""
    for raw in text.lstrip("\ufeff").replace("\r\n", "\n").split("\n"):
        if raw.endswith("\\"):  # a trailing backslash continues the value on the next line
            pending += raw[:-1] + "\n"
            continue
        lines.append(pending + raw)
        pending = ""
    out = {"header": {}, "global": {}, "events": [], "objects": {}, "removed": {}}
    t = 0.0
    for raw in lines:
        line = raw.strip()
        if not line or line.startswith("//"):
            continue
        if line.startswith(("FileType=", "FileVersion=")):
            key, _, value = line.partition("=")
            out["header"][key] = value
        elif line.startswith("#"):
            t = float(line[1:])
        elif line.startswith("-"):
            out["removed"][line[1:].lower()] = t
        else:
            oid, *props = _UNESCAPED_COMMA.split(line)
            oid = oid.lower()
            for prop in props:
                key, _, value = prop.partition("=")
                value = value.replace("\\,", ",")
                if oid == "0":
                    if key == "Event":
                        out["events"].append((t, value))
                    else:
                        out["global"][key] = value
                    continue
                obj = out["objects"].setdefault(oid, {"props": {}, "T": []})
                if key == "T":
                    prev = obj["T"][-1][1] if obj["T"] else ()
                    fields = tuple(float(f) if f else (prev[j] if j < len(prev) else None)
                                   for j, f in enumerate(value.split("|")))
                    obj["T"].append((t, fields))
                else:
                    obj["props"][key] = value
    return out
