"""Any JSBSim aircraft as a testbed airframe: one of JSBSim's own library (``airframe:
{jsbsim: c172x}``) or a folder holding a JSBSim aircraft XML and no ``airframe.yaml``.

The user's files are never edited. :func:`materialize` makes a generated copy in a cache
folder keyed by the content of every file the aircraft loads (its folder's XML files and the
engine, thruster and system files it names) and of this generator:

    <cache>/<name>-<digest>/aircraft/<name>/
        <name>.xml              the aircraft's, with the ENVELOPE system and the testbed's
                                autopilot system (``Systems/uavform-autopilot.xml``) added
        Engines/, Systems/      the files it names, copied from the library where needed
        uavform-foreign.json    the trim sweep, design speeds and designed loops (the stamp:
                                a copy without it is incomplete and made again)

``<cache>`` is ``$UAVFORM_CACHE_DIR``, else ``$XDG_CACHE_HOME/uavform``, else
``~/.cache/uavform``. A second resolution of unchanged files reuses the copy; an edited
file gives another digest and a new copy.

What is added, and why (the testbed's autopilot template, ``autopilot_template.xml``, is
shared with the parameter-file airframes):

* an interface channel that defines what the template and the plant read of an airframe:
  ``fcs/{pitch,roll,yaw}-cmd-sum`` (pilot + trim command, clipped as the aircraft's own
  summers clip them) and ``aero/function/CL`` (lift over qbar S) where the aircraft has none;
* the autopilot's surface increments routed into the aircraft's pilot inputs
  (``fcs/elevator-cmd-norm`` etc.) through a first-order servo (``SERVO_TAU_S``) while
  engaged; disengaged the route writes the pilot input back unchanged, so JSBSim's trim and
  linearisation see the bare aircraft;
* the thrust channel: a PI loop on the achieved thrust (``propulsion/engine/thrust-lbs``)
  that moves the throttle from its trimmed value (a piston engine's throttle is not thrust),
  its gains from the throttle-thrust slope of the level-trim sweep.

The loops are designed as for uav20 and uav7 (:mod:`uavform.airframes.design`): a level-trim
sweep (``SWEEP_*``) finds the speed range the aircraft trims in (the lowest speed stands for
its stall speed, the highest for full throttle), the design speeds are chosen in it
(``DESIGN_LOW_FACTOR`` x the lowest, ``DESIGN_HIGH_FACTOR`` x the highest, and their middle,
the reference), and at each the bare aircraft is trimmed and linearised. Everything is in
normalised surface units (the linearisation's inputs are the normalised commands).

The envelope it declares: the structural limit load factors of its certification category,
taken from its weight (FAR 23 normal category up to 12 500 lb: n = 2.1 + 24000 / (W + 10000),
at most 3.8, negative 0.4 n; heavier: FAR 25, +2.5 / -1), the bank of a level turn at that
load factor (at most 85 deg, the shipped airframes' value), and the level-flight thrust at
the top of the sweep (the thrust the engine gives at full throttle there, a lower bound of
what it gives at lower speeds).

An aircraft is refused (:class:`~uavform.errors.AircraftLoadError` with the reason) when it
does not load, has not exactly one engine, does not trim level over a speed range wide
enough for design speeds, or its linearisation is not finite.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import re
import shutil
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from string import Template
from types import SimpleNamespace

import numpy as np

from uavform.errors import AircraftLoadError, TrimError, UavformError
from uavform.airframes.build import PA_TO_PSF, _g, air_density, gain_xml
from uavform.airframes.params import Gains
from uavform.config.constants import PAPER_LIMITS
from uavform.plants.jsbsim import properties as props
from uavform.plants.jsbsim.airframe import Airframe

CACHE_ENV = "UAVFORM_CACHE_DIR"
STAMP = "uavform-foreign.json"
SYSTEM_FILE = "uavform-autopilot"
GENERATOR_VERSION = "1"   # part of the digest: a change of the generated files' form makes new copies
SERVO_TAU_S = 0.05        # autopilot servo: first order, 0.05 s (the shipped airframes'; 0.1 s leaves the c172x short period at zeta 0.42-0.57)
SERVO_RATE_NORM_PS = 2.0  # its rate limit: full travel (norm 1) in 0.5 s
ALTITUDE_M = 80.0         # the altitude the sweep trims at and the loops are designed at (the paper's)
SWEEP_START_MPS = 10.0
SWEEP_STEP_MPS = 2.5
SWEEP_STOP_MPS = 320.0
SWEEP_FAILS_TO_STOP = 4   # JSBSim's trim misses single speeds inside some aircraft's range
DESIGN_LOW_FACTOR = 1.5   # lowest design speed / lowest level-trim speed (the 2 g turn's C_L at V/sqrt2 still trims)
DESIGN_HIGH_FACTOR = 0.9  # highest design speed / highest level-trim speed
ROLL_RATE_SHARE = 0.75    # declared roll rate at a design speed: this share of its full-aileron steady rate (uav7's)
# design.py's models are per "rad" of surface and its gain scans run to 0.5 per rad/s: here one
# such unit is DESIGN_UNIT_NORM of the normalised command (full scale), so the scans reach 2 norm
# per rad/s, what a full-size aircraft's dampers need
DESIGN_UNIT_NORM = 4.0
THRUST_LOOP_GAIN = 0.5    # thrust loop: proportional throttle per N x the throttle-thrust slope (1.0: 38 % overshoot)
# its integral corner, 1/s. A feed-forward over the measured throttle-thrust slope with the PI on
# a reference model of the engine's lag (as the load factor's) removed the overshoot but left the
# c172x slower (t90 3.6-4.3 s against 1.8-2.3 s) and 20-24 N short after five lags at 34-46 m/s
THRUST_LOOP_CORNER = 2.0
# the stall protection flies the lift curve this far inside <alphalimits> (then over 1.1^2 in
# C_L, as for the shipped airframes): 2 deg left the c172x's push-overs in paper_a 0.2 deg past its trough
ALPHA_MARGIN_DEG = 3.0
MAX_DEFINED = 10          # FlightGear-only properties defined 0 before an aircraft is refused
BANK_MAX_DEG = 85.0       # the largest bank any airframe declares
FAR23_MAX_LB = 12500.0
LB_PER_KG = 2.20462262


def cache_root() -> Path:
    """The cache folder of generated copies (``$UAVFORM_CACHE_DIR``, else the user's cache)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "uavform"


def library_root() -> Path:
    """JSBSim's own aircraft library (the folder the jsbsim package ships)."""
    os.environ.setdefault("JSBSIM_DEBUG", "0")
    import jsbsim  # noqa: PLC0415 (start-up time: only for a foreign airframe)

    return Path(jsbsim.get_default_root_dir())


def library_aircraft() -> list[str]:
    """Names of the library's aircraft (folders holding ``<name>/<name>.xml``)."""
    root = library_root() / "aircraft"
    return sorted(d.name for d in root.iterdir() if (d / f"{d.name}.xml").is_file())


def model_file(folder: Path) -> Path | None:
    """The JSBSim aircraft XML of ``folder``: ``<folder name>.xml``, else its one ``fdm_config``."""
    own = folder / f"{folder.name}.xml"
    if own.is_file():
        return own
    found = []
    for path in sorted(folder.glob("*.xml")):
        try:
            if ET.parse(path).getroot().tag == "fdm_config":
                found.append(path)
        except (OSError, ET.ParseError):
            continue
    return found[0] if len(found) == 1 else None


def is_testbed_ready(folder: Path) -> bool:
    """A folder the testbed loads as it is: its XML declares the ENVELOPE (every airframe
    built from a parameter file, or generated here, does)."""
    xml = folder / f"{folder.name}.xml"
    return xml.is_file() and "envelope/ng-max" in xml.read_text(errors="replace")


def source_folder(airframe: str | os.PathLike) -> Path | None:
    """The foreign aircraft ``airframe`` names (a folder without the testbed's files, or a
    name of JSBSim's library), or None when it names no foreign aircraft."""
    text = os.fspath(airframe)
    path = Path(text)
    if os.sep in text or "/" in text or path.is_dir():
        if path.is_dir() and not (path / "airframe.yaml").is_file() and not is_testbed_ready(path) \
                and model_file(path) is not None:
            return path
        return None
    lib = library_root() / "aircraft" / text
    return lib if (lib / f"{text}.xml").is_file() else None


# -- the files an aircraft loads, and their digest ---------------------------------------------
def _find(name: str, folder: Path, kinds: tuple[str, ...]) -> Path | None:
    lib = library_root()
    places = [folder / k for k in kinds] + [folder] + [lib / k.lower().rstrip("s") for k in kinds] + \
             [lib / k.lower() for k in kinds]
    for place in places:
        for candidate in (place / f"{name}.xml", place / name):
            if candidate.is_file():
                return candidate
    return None


def referenced_files(folder: Path, xml: Path) -> dict[str, Path]:
    """Relative path in the copy -> source file: the folder's XML files and the engines,
    thrusters and systems the aircraft XML names (found beside it or in the library)."""
    files = {p.relative_to(folder).as_posix(): p for p in sorted(folder.rglob("*.xml")) if p.is_file()}
    root = ET.parse(xml).getroot()
    for tag, kinds, sub in (("engine", ("Engines",), "Engines"), ("thruster", ("Engines",), "Engines"),
                            ("system", ("Systems",), "Systems")):
        for element in root.iter(tag):
            name = element.get("file")
            if not name:
                continue
            found = _find(name, folder, kinds)
            if found is None:
                raise AircraftLoadError(f"{xml}: the {tag} file {name!r} is neither beside it nor in JSBSim's library")
            files.setdefault(f"{sub}/{found.name}", found)
    return files


def _generator_digest() -> str:
    here = Path(__file__)
    # the generator, its template and the loop design it runs (a design change makes new copies)
    parts = (here, here.with_name("autopilot_template.xml"), here.with_name("design.py"))
    return hashlib.sha256(b"".join(p.read_bytes() for p in parts)).hexdigest()


def content_digest(folder: Path) -> str:
    """The digest of everything the generated copy is made from (16 hex digits)."""
    xml = model_file(folder)
    h = hashlib.sha256(f"{GENERATOR_VERSION}\n{_generator_digest()}\n".encode())
    for rel, path in sorted(referenced_files(folder, xml).items()):
        h.update(rel.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:16]


# -- the generated copy -------------------------------------------------------------------------
def materialize(airframe: str | os.PathLike) -> Path:
    """The generated copy of the foreign aircraft ``airframe`` (made on first use, then
    reused while the source files are unchanged). AircraftLoadError names the reason an
    aircraft is refused."""
    src = source_folder(airframe)
    if src is None:
        raise AircraftLoadError(f"{os.fspath(airframe)!r} is neither a folder holding a JSBSim aircraft XML "
                                f"nor an aircraft of JSBSim's library")
    return _materialize(str(src.resolve()), content_digest(src), str(cache_root()))


@functools.lru_cache(maxsize=64)
def _materialize(src: str, digest: str, cache: str) -> Path:
    src_path = Path(src)
    xml = model_file(src_path)
    name = xml.stem
    final_root = Path(cache) / f"{name}-{digest}"
    target = final_root / "aircraft" / name
    if (target / STAMP).is_file():
        return target
    refused = final_root.with_name(final_root.name + ".refused")
    if refused.is_file():
        raise AircraftLoadError(refused.read_text().strip())
    Path(cache).mkdir(parents=True, exist_ok=True)
    tmp_root = Path(tempfile.mkdtemp(prefix=f".{name}-", dir=cache))
    try:
        folder = tmp_root / "aircraft" / name
        folder.mkdir(parents=True)
        for rel, path in referenced_files(src_path, xml).items():
            rel = f"{name}.xml" if path == xml else rel
            (folder / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(path, folder / rel)
        try:
            info = _generate(folder, name, src_path)
        except (AircraftLoadError, TrimError, UavformError) as exc:
            reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            refused.write_text(f"{name}: {reason}\n")
            raise AircraftLoadError(f"{name}: {reason}") from None
        (folder / STAMP).write_text(json.dumps(info, indent=1, sort_keys=True) + "\n")
        try:
            os.rename(tmp_root, final_root)
        except OSError:   # another process made the same copy first: its bytes are the same
            shutil.rmtree(tmp_root, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp_root, ignore_errors=True)
        raise
    return target


def stamp(folder: str | os.PathLike) -> dict | None:
    """What the generation found for a generated copy (sweep, design), None for any other folder."""
    path = Path(folder) / STAMP
    return json.loads(path.read_text()) if path.is_file() else None


def _write_model(folder: Path, name: str, envelope: dict, defined: tuple[str, ...] = ()) -> None:
    """The aircraft XML with the ENVELOPE and the autopilot system added (text insertion:
    the rest of the file stays byte for byte the user's); ``defined``: properties the aircraft
    reads but only FlightGear provides, defined 0."""
    path = folder / f"{name}.xml"
    text = path.read_text()
    marker = "<!-- uavform: added -->"
    if marker in text:
        text = text[:text.index(marker)] + text[text.index("<!-- uavform: end -->") + len("<!-- uavform: end -->"):]
    added = (f'{marker}\n  <system name="{name}-envelope">\n'
             f'    <property value="{envelope["n_g_max"]:.4g}">envelope/ng-max</property>\n'
             f'    <property value="{envelope["n_g_min"]:.4g}">envelope/ng-min</property>\n'
             f'    <property value="{envelope["bank_max_deg"]:.4g}">envelope/bank-max-deg</property>\n'
             f'    <property value="{envelope["thrust_max_n"]:.6g}">envelope/thrust-max-n</property>\n'
             + "".join(f'    <property value="{envelope[key]:.6g}">{prop}</property>\n'
                       for key, prop in zip(("alpha_data_min_deg", "alpha_data_max_deg"), props.ALPHA_DATA_PROPERTIES)
                       if key in envelope)
             + "".join(f'    <property value="0">{p}</property>  <!-- read by the aircraft, set only by FlightGear -->\n'
                       for p in defined)
             + f'  </system>\n  <system file="{SYSTEM_FILE}"/>\n<!-- uavform: end -->\n')
    # before the aircraft's own <system>, <autopilot> and <flight_control>: JSBSim runs the
    # FCS channels in load order, so the route writes the pilot inputs before the FCS reads them
    m = re.search(r"<(system|autopilot|flight_control)[\s>/]", text)
    if m is None:
        m = re.search(r"<aerodynamics[\s>]", text)
    if m is None:
        raise AircraftLoadError(f"{path}: no <flight_control> or <aerodynamics> section")
    line_start = text.rfind("\n", 0, m.start()) + 1
    path.write_text(text[:line_start] + added + text[line_start:])


def _interface_channel(has_cl: bool) -> str:
    def sum_(out, pilot, trim):
        return (f'    <summer name="{out}">\n      <input>{pilot}</input>\n      <input>{trim}</input>\n'
                f'      <clipto><min>-1</min><max>1</max></clipto>\n    </summer>\n')
    cl = "" if has_cl else (
        '    <fcs_function name="aero/function/CL">\n      <function>\n        <quotient>\n'
        '          <property>forces/fwz-aero-lbs</property>\n'
        '          <max><product><property>aero/qbar-psf</property><property>metrics/Sw-sqft</property></product>'
        '<value>0.01</value></max>\n        </quotient>\n      </function>\n    </fcs_function>\n')
    return ('  <!-- uavform interface: what the autopilot template and the plant read of an airframe -->\n'
            '  <channel name="ap-interface">\n'
            + sum_("fcs/pitch-cmd-sum", "fcs/elevator-cmd-norm", "fcs/pitch-trim-cmd-norm")
            + sum_("fcs/roll-cmd-sum", "fcs/aileron-cmd-norm", "fcs/roll-trim-cmd-norm")
            + sum_("fcs/yaw-cmd-sum", "fcs/rudder-cmd-norm", "fcs/yaw-trim-cmd-norm")
            + cl + '  </channel>\n')


def _route_channel() -> str:
    out = ['  <!-- the autopilot\'s increments into the aircraft\'s pilot inputs, through the servo, on the',
           '       value they held at engagement; disengaged, the pilot input is written back unchanged -->',
           '  <channel name="ap-route">']
    for surface, pilot in (("elevator", "fcs/elevator-cmd-norm"), ("aileron", "fcs/aileron-cmd-norm"),
                           ("rudder", "fcs/rudder-cmd-norm")):
        out += [f'    <actuator name="ap/servo/{surface}">',
                f'      <input>ap/{surface}-cmd-norm</input>',
                f'      <lag>{1.0 / SERVO_TAU_S:g}</lag>',
                f'      <rate_limit>{SERVO_RATE_NORM_PS:g}</rate_limit>',
                '      <clipto><min>-1</min><max>1</max></clipto>',
                '    </actuator>',
                # JSBSim's trim leaves its aileron and rudder in the pilot inputs: the increments
                # are added to the value latched at engagement
                f'    <switch name="ap/route/{surface}-ref">',
                f'      <default value="ap/route/{surface}-ref"/>',
                f'      <test value="{pilot}">ap/engage LT 0.5</test>',
                '    </switch>',
                f'    <summer name="ap/route/{surface}-sum">',
                f'      <input>ap/route/{surface}-ref</input>',
                f'      <input>ap/servo/{surface}</input>',
                '      <clipto><min>-1</min><max>1</max></clipto>',
                '    </summer>',
                f'    <switch name="ap/route/{surface}">',
                f'      <default value="{pilot}"/>',
                f'      <test value="ap/route/{surface}-sum">ap/engage GE 0.5</test>',
                f'      <output>{pilot}</output>',
                '    </switch>']
    out.append('  </channel>')
    return "\n".join(out) + "\n"


def _throttle_channel(kp: float, ki: float) -> str:
    return f"""  <!-- thrust: a PI loop on the achieved thrust (the engine's throttle is not thrust: a piston
       engine and propeller give a thrust that follows throttle, RPM and airspeed). The throttle
       moves from its trimmed value (latched while disengaged); gains from the throttle-thrust
       slope of the level-trim sweep (foreign.py). Disengaged, the throttle is left to the trim. -->
  <channel name="ap-throttle">
    <switch name="ap/thrust/throttle-ref">
      <default value="ap/thrust/throttle-ref"/>
      <test value="fcs/throttle-cmd-norm">ap/engage LT 0.5</test>
    </switch>
    <fcs_function name="ap/thrust/error-n">
      <function>
        <product>
          <property>ap/engaged</property>
          <difference>
            <property>ap/thrust-cmd-lim</property>
            <product><property>propulsion/engine/thrust-lbs</property><value>4.4482216152605</value></product>
          </difference>
        </product>
      </function>
    </fcs_function>
    <fcs_function name="ap/thrust/integ-trigger">
      <function>
        <ifthen>
          <lt><property>ap/engage</property><value>0.5</value></lt>
          <value>-1</value>
          <or>
            <and>
              <ge><property>ap/thrust/throttle-sum</property><value>0.999</value></ge>
              <gt><property>ap/thrust/error-n</property><value>0</value></gt>
            </and>
            <and>
              <le><property>ap/thrust/throttle-sum</property><value>0.001</value></le>
              <lt><property>ap/thrust/error-n</property><value>0</value></lt>
            </and>
          </or>
        </ifthen>
      </function>
    </fcs_function>
    <pid name="ap/thrust/pi">
      <input>ap/thrust/error-n</input>
      <kp>{kp:.6g}</kp>
      <ki>{ki:.6g}</ki>
      <kd>0</kd>
      <trigger>ap/thrust/integ-trigger</trigger>
    </pid>
    <summer name="ap/thrust/throttle-sum">
      <input>ap/thrust/throttle-ref</input>
      <input>ap/thrust/pi</input>
      <clipto><min>0</min><max>1</max></clipto>
    </summer>
    <switch name="ap/thrust/throttle-route">
      <default value="fcs/throttle-cmd-norm"/>
      <test value="ap/thrust/throttle-sum">ap/engage GE 0.5</test>
      <output>fcs/throttle-cmd-norm</output>
    </switch>
  </channel>"""


def _autopilot_system(values: dict, kp: float, ki: float, has_cl: bool) -> str:
    """Systems/uavform-autopilot.xml: the shared template, its thrust channel replaced by the
    loop on the achieved thrust, between the interface and the route channels."""
    template = Path(__file__).with_name("autopilot_template.xml").read_text()
    text = Template(template).substitute(values)
    text = re.sub(r'  <!-- thrust: open loop.*?</channel>', lambda _m: _throttle_channel(kp, ki), text, flags=re.S)
    opening = re.search(r"<system name=\"[^\"]*\">\n", text)
    text = text[:opening.end()] + _interface_channel(has_cl) + text[opening.end():]
    return text.replace("</system>", _route_channel() + "</system>")


def _design_namespace(envelope_roll_rate_dps: float):
    """What :mod:`uavform.airframes.design` reads of an airframe, in normalised surface units:
    full scale (1 norm) is 1 / ``DESIGN_UNIT_NORM`` of design.py's 'rad'."""
    full = math.degrees(1.0 / DESIGN_UNIT_NORM)
    surfaces = SimpleNamespace(elevator=SimpleNamespace(max_deg=full), aileron=SimpleNamespace(max_deg=full),
                               rudder=SimpleNamespace(max_deg=full),
                               servo=SimpleNamespace(tau_s=SERVO_TAU_S))
    envelope = SimpleNamespace(altitude_m=ALTITUDE_M, roll_rate_max_dps=envelope_roll_rate_dps)
    return SimpleNamespace(params=SimpleNamespace(surfaces=surfaces, envelope=envelope,
                                                  planet=SimpleNamespace(g_mps2=9.80665)))


def structural_limits(mass_kg: float) -> tuple[float, float]:
    """The limit load factors of the certification category the weight puts an aircraft in."""
    w_lb = mass_kg * LB_PER_KG
    if w_lb <= FAR23_MAX_LB:
        n = min(3.8, 2.1 + 24000.0 / (w_lb + 10000.0))
        return n, -0.4 * n
    return 2.5, -1.0


def level_sweep(folder: Path) -> list[dict]:
    """Level trims from ``SWEEP_START_MPS`` up in ``SWEEP_STEP_MPS`` steps, until
    ``SWEEP_FAILS_TO_STOP`` fail in a row after one succeeded: each row the speed and, where it
    trimmed, alpha, throttle, thrust, drag, lift and C_L; else the reason."""
    from uavform.plants.jsbsim.airframe import Airframe  # noqa: PLC0415 (start-up time: JSBSim)

    rows, succeeded, failed_in_row = [], False, 0
    v = SWEEP_START_MPS
    while v <= SWEEP_STOP_MPS and not (succeeded and failed_in_row >= SWEEP_FAILS_TO_STOP):
        model = Airframe(airframe=folder)
        try:
            r = model.trim(v, altitude_m=ALTITUDE_M)
        except TrimError as exc:
            rows.append({"speed_mps": v, "trimmed": False, "reason": str(exc)})
            failed_in_row += 1
        else:
            q_s = 0.5 * r.rho_kgm3 * r.speed_mps**2 * model.get(props.WING_AREA)
            rows.append({"speed_mps": v, "trimmed": True, "alpha_deg": r.alpha_deg, "throttle": r.throttle,
                         "thrust_n": r.thrust_n, "drag_n": r.drag_n, "lift_n": r.lift_n, "cl": r.lift_n / q_s,
                         "mass_kg": r.mass_kg, "weight_n": r.weight_n})
            succeeded, failed_in_row = True, 0
        v = round(v + SWEEP_STEP_MPS, 6)
    return rows


def _add_alpha_limits(xml: Path, lo_deg: float, hi_deg: float) -> None:
    """Insert ``<alphalimits>`` at the start of the copy's ``<aerodynamics>`` section."""
    text = xml.read_text()
    m = re.search(r"<aerodynamics[^>]*>", text)
    if m is None:
        raise AircraftLoadError(f"{xml}: no <aerodynamics> section")
    xml.write_text(text[:m.end()] + f'\n    <alphalimits unit="DEG"><min>{lo_deg:.2f}</min><max>{hi_deg:.2f}</max>'
                   f'</alphalimits>  <!-- uavform: from the level-trim sweep -->' + text[m.end():])


ALPHA_VARIABLES = {"aero/alpha-rad": 1.0, "aero/alpha-deg": math.pi / 180.0}


def lift_data_alpha_range_deg(xml: Path) -> tuple[float, float] | None:
    """The alpha range [deg] of the aircraft's lift data: the first and last alpha breakpoint
    of its main lift table (of the LIFT axis' tables that look up alpha, ``aero/alpha-rad`` or
    ``-deg`` as the row or only variable, the one whose values span most: the C_L(alpha)
    curve, not an increment). Beyond it JSBSim holds the table's end value, so the model says
    nothing there. None where no lift table looks up alpha."""
    root = ET.parse(xml).getroot()
    best, best_span = None, -1.0
    for axis in root.iter("axis"):
        if (axis.get("name") or "").upper() not in ("LIFT", "CL"):
            continue
        for table in axis.iter("table"):
            variables = table.findall("independentVar")
            row = next((v for v in variables if v.get("lookup", "row") == "row"), None)
            scale = ALPHA_VARIABLES.get((row.text or "").strip()) if row is not None else None
            data = table.find("tableData")
            if scale is None or data is None or data.text is None:
                continue
            lines = [line.split() for line in data.text.strip().splitlines() if line.split()]
            # a 2-D table's first line holds the column breakpoints only
            rows = lines[1:] if len(variables) > 1 else lines
            try:
                alphas = [float(r[0]) * scale for r in rows]
                values = [float(x) for r in rows for x in r[1:]]
            except (ValueError, IndexError):
                continue
            if alphas and values and max(values) - min(values) > best_span:
                best, best_span = (min(alphas), max(alphas)), max(values) - min(values)
    return None if best is None else (math.degrees(best[0]), math.degrees(best[1]))


THRUST_LAG_THROTTLE_STEP = 0.2   # the throttle step the engine's lag is measured with
THRUST_LAG_SPAN_S = 10.0         # flown for this long: the change at its end is the full change


def thrust_lag_s(folder: Path, speed_mps: float) -> float:
    """How long the engine's thrust takes to 63 % of its change after a throttle step of
    ``THRUST_LAG_THROTTLE_STEP`` (down where the trim's throttle is within it of full) from the
    level trim at ``speed_mps``, the aircraft otherwise left on its trim: the propeller's RPM
    and the engine's manifold follow the throttle, the thrust follows them."""
    model = Airframe(airframe=folder)
    model.trim(speed_mps, altitude_m=ALTITUDE_M)
    throttle = model.get(props.THROTTLE_CMD)
    step = THRUST_LAG_THROTTLE_STEP if throttle + THRUST_LAG_THROTTLE_STEP <= 1.0 else -THRUST_LAG_THROTTLE_STEP
    read = model.properties.getter(props.THRUST)
    start = read()
    model.set(props.THROTTLE_CMD, throttle + step)
    thrust = []
    for _ in range(int(round(THRUST_LAG_SPAN_S / model.dt))):
        model.step()
        thrust.append(read() - start)
    if not abs(thrust[-1]) > 1e-3 * max(abs(start), 1.0):
        raise AircraftLoadError(f"its thrust does not follow a throttle step at {speed_mps:g} m/s")
    change = np.asarray(thrust) / thrust[-1]
    return float((np.argmax(change >= 1.0 - math.exp(-1.0)) + 1) * model.dt)


def _engines(xml: Path) -> int:
    return len(list(ET.parse(xml).getroot().iter("engine")))


def _generate(folder: Path, name: str, src: Path) -> dict:
    from uavform.airframes import design  # noqa: PLC0415 (start-up time: JSBSim)

    xml = folder / f"{name}.xml"
    engines = _engines(xml)
    if engines != 1:
        raise AircraftLoadError(f"has {engines} engines; the testbed commands the thrust of exactly one")
    text = xml.read_text(errors="replace")
    has_cl = 'name="aero/function/CL"' in text
    (folder / "Systems").mkdir(exist_ok=True)
    placeholder_env = {"n_g_max": 3.8, "n_g_min": -1.52, "bank_max_deg": BANK_MAX_DEG, "thrust_max_n": 1.0}
    _write_model(folder, name, placeholder_env)

    def constants(thrust_max, v_ref, v_min, gains_props, schedule, extra):
        qbar_ref_psf = round(0.5 * air_density(ALTITUDE_M) * v_ref**2 * PA_TO_PSF, 1)
        base = {"name": name, "qbar_ref_psf": f"{qbar_ref_psf:.1f}",
                "qbar_floor_psf": f"{0.5 * air_density(ALTITUDE_M) * (0.5 * v_min) ** 2 * PA_TO_PSF:.2f}",
                "v_ref": f"{v_ref:g}", "altitude": f"{ALTITUDE_M:g}", "thrust_max_n": f"{thrust_max:.6g}",
                "ng_min": repr(PAPER_LIMITS["n_g_min"]), "ng_max": repr(PAPER_LIMITS["n_g_max"]),
                "bank_max_rad": repr(math.radians(PAPER_LIMITS["bank_max_deg"])),
                "bank_max_deg": f"{PAPER_LIMITS['bank_max_deg']:g}", "thrust_min_n": f"{PAPER_LIMITS['thrust_min_n']:g}",
                "throttle_per_n": _g(1.0 / max(thrust_max, 1e-6)), "spool_tau_s": "0",
                "gain_properties": gains_props, "gain_schedule": schedule,
                "bank_integ_window": "0.05", "roll_yaw_ff": "", "roll_yaw_ff_input": "",
                "turn_aileron_ff": "", "turn_aileron_ff_input": "",
                "aileron_max_deg": "1 norm", "rudder_max_deg": "1 norm", "stall_margin": "1.1"}
        base.update(extra)
        return qbar_ref_psf, base

    placeholder = Gains(ng_ff=0.0, ng_model_length_m=10.0, ng_kp=0.0, ng_ki=0.0, pitch_damp=0.0, bank_kp=1.0,
                        roll_rate_max_rps=1.0, roll_kp=0.0, bank_ki=0.0, bank_integ_window_rad=0.05, yaw_damp=0.0,
                        beta_kp=0.0, beta_ki=0.0)
    gp, _ = gain_xml((50.0,), (10.0,), (placeholder,))
    blank = {k: "0" for k in ("roll_ff_length_ft", "yaw_ff_length_ft", "ari", "cl_p", "cl_da", "cn_r", "cn_dr",
                              "cn_da", "alpha_attached_min", "alpha_attached_max", "cl_attached_min",
                              "cl_attached_max")}
    blank.update(cl_protected_max="9", cl_protected_min="-9")
    _, values = constants(1.0, 50.0, 20.0, gp, "", blank)
    (folder / "Systems" / f"{SYSTEM_FILE}.xml").write_text(_autopilot_system(values, 0.0, 0.0, has_cl))
    defined: tuple[str, ...] = ()
    while True:
        try:   # loaded, initialised and stepped: JSBSim reads a missing property at run time
            probe = Airframe(airframe=folder)
            probe.set_initial_conditions(ALTITUDE_M, 40.0)
            probe.step()
            break
        except Exception as exc:  # noqa: BLE001 (JSBSim's own exceptions carry the property's name)
            # a property only FlightGear sets (JSBSim alone lacks it): defined 0, up to MAX_DEFINED
            missing = re.search(r"The property (\S+) does not exist", str(exc))
            if missing is None or len(defined) >= MAX_DEFINED or missing.group(1) in defined:
                raise AircraftLoadError(f"does not load with the testbed's autopilot: "
                                        f"{str(exc).splitlines()[0][-300:]}") from None
            defined += (missing.group(1),)
            _write_model(folder, name, placeholder_env, defined)

    probe = Airframe(airframe=folder)
    alpha_lo, alpha_hi = (math.degrees(probe.get(p)) for p in (props.ALPHA_MIN, props.ALPHA_MAX))
    sweep = level_sweep(folder)
    added_limits = not alpha_hi > alpha_lo
    if added_limits:
        # no <alphalimits> (the stall monitor's): from the sweep, the lowest level trim's alpha
        # (below it the trim fails: past the lift peak) and a trough half as far below the
        # zero-lift alpha of the lift curve fitted to the trims; added to the copy
        ok = [r for r in sweep if r["trimmed"]]
        if len(ok) < 2:
            raise AircraftLoadError("trims in level flight at fewer than two speeds from "
                                    f"{SWEEP_START_MPS:g} m/s at {ALTITUDE_M:g} m")
        k, c = np.polyfit([r["alpha_deg"] for r in ok], [r["cl"] for r in ok], 1)
        alpha_hi = ok[0]["alpha_deg"] + 1.0
        alpha0 = -c / k if k > 0 else 0.0
        alpha_lo = alpha0 - 0.5 * (alpha_hi - alpha0)
    data = lift_data_alpha_range_deg(xml)
    if added_limits and data is not None:
        # limits of its own the testbed adds stay within the model's lift data
        alpha_lo, alpha_hi = max(alpha_lo, data[0]), min(alpha_hi, data[1])
    if added_limits:
        _add_alpha_limits(xml, alpha_lo, alpha_hi)
    for r in sweep:   # a level trim past the lift peak is a stall for the plant's monitor
        if r["trimmed"] and not alpha_lo < r["alpha_deg"] < alpha_hi:
            r.update(trimmed=False, reason=f"alpha {r['alpha_deg']:.1f} deg outside <alphalimits> "
                                           f"{alpha_lo:g}..{alpha_hi:g} deg")
    # the speed range: the longest run of consecutive speeds that trim (isolated trims or misses
    # outside it are kept in the sweep, not flown)
    runs, current = [], []
    for r in sweep:
        if r["trimmed"]:
            current.append(r)
        elif current:
            runs.append(current)
            current = []
    runs.append(current)
    trimmed = max(runs, key=len)
    if not trimmed:
        reasons = sorted({r["reason"].split(": ", 1)[-1][:160] for r in sweep})
        raise AircraftLoadError(f"trims in level flight at no speed from {SWEEP_START_MPS:g} to "
                                f"{sweep[-1]['speed_mps']:g} m/s at {ALTITUDE_M:g} m ({reasons[0]})")
    v_min, v_max = trimmed[0]["speed_mps"], trimmed[-1]["speed_mps"]
    lo = round(DESIGN_LOW_FACTOR * v_min * 2) / 2
    hi = round(DESIGN_HIGH_FACTOR * v_max * 2) / 2
    if hi < 1.2 * lo:
        raise AircraftLoadError(f"trims level only from {v_min:g} to {v_max:g} m/s: too narrow a range for design "
                                f"speeds ({DESIGN_LOW_FACTOR:g} x the lowest must be below {DESIGN_HIGH_FACTOR:g} x "
                                f"the highest / 1.2)")
    ref = round((lo + hi) / 2 * 2) / 2
    speeds = (lo, ref, hi)
    mass = trimmed[0]["mass_kg"]
    n_max, n_min = structural_limits(mass)
    thrust_max = trimmed[-1]["thrust_n"]
    top = trimmed[-1]
    at_ref = min(trimmed, key=lambda r: abs(r["speed_mps"] - ref))
    if top["throttle"] - at_ref["throttle"] > 1e-3:
        slope = (top["thrust_n"] - at_ref["thrust_n"]) / (top["throttle"] - at_ref["throttle"])
    else:
        slope = top["thrust_n"] / max(top["throttle"], 1e-3)
    if not slope > 0:
        raise AircraftLoadError(f"its level-trim thrust does not grow with throttle (slope {slope:g} N per throttle)")
    kp = THRUST_LOOP_GAIN / slope
    ki = THRUST_LOOP_CORNER * kp

    def lin(v):
        try:
            result = design.linearise(_design_namespace(0.0), v, folder)
        except TrimError as exc:
            raise AircraftLoadError(f"design trim failed: {exc}") from None
        if not all(np.all(np.isfinite(m)) for m in (result.a_lon, result.b_lon, result.a_lat, result.b_ail,
                                                     result.b_rud)):
            raise AircraftLoadError(f"JSBSim's linearisation at {v:g} m/s is not finite")
        return result

    lins = [lin(v) for v in speeds]
    turns = [lin(design.turn_equivalent_speed(v)) for v in speeds]
    # full-aileron steady roll rate at each design speed (B is per design unit = DESIGN_UNIT_NORM norm)
    full_rates = [abs(math.degrees(-a.b_ail[1] / DESIGN_UNIT_NORM / a.a_lat[1, 1])) for a in lins]
    declared = [ROLL_RATE_SHARE * r for r in full_rates]
    qbar_ref_psf = round(0.5 * air_density(ALTITUDE_M) * ref**2 * PA_TO_PSF, 1)
    points = [design.design_point(_design_namespace(rate), a, b) for rate, a, b in zip(declared, lins, turns)]
    gains = [design.point_gains(_design_namespace(rate), p, a.qbar_pa, qbar_ref_psf / PA_TO_PSF)
             for rate, p, a in zip(declared, points, lins)]
    qbars = [a.qbar_pa * PA_TO_PSF for a in lins]
    gp, schedule = gain_xml(speeds, qbars, gains)

    # fixed feed-forwards at the reference point, from its linearisation (norm per rad/s x V = ft)
    r_lin = lins[1]
    v_ft = ref / props.M_PER_FT
    l_p, l_da = r_lin.a_lat[1, 1], r_lin.b_ail[1] / DESIGN_UNIT_NORM   # per norm
    n_r, n_dr, n_da = r_lin.a_lat[2, 2], r_lin.b_rud[2] / DESIGN_UNIT_NORM, r_lin.b_ail[2] / DESIGN_UNIT_NORM
    model = Airframe(airframe=folder)
    trim_ref = model.trim(ref, altitude_m=ALTITUDE_M)
    area = model.get(props.WING_AREA)
    cl_ref = trim_ref.lift_n / (0.5 * trim_ref.rho_kgm3 * ref**2 * area)
    # the lift curve fitted to the sweep's trims, at the ends of <alphalimits> (the stall monitor's)
    # over the design range (attached flow; the slow trims carry the thrust's and the stall's share)
    linear = [r for r in trimmed if r["speed_mps"] >= lo] or trimmed
    slope_cl, cl0 = np.polyfit([r["alpha_deg"] for r in linear], [r["cl"] for r in linear], 1)
    cl_max = min(trimmed[0]["cl"], cl0 + slope_cl * (alpha_hi - ALPHA_MARGIN_DEG))
    cl_min = min(cl0 + slope_cl * (alpha_lo + ALPHA_MARGIN_DEG), 0.0)
    extra = {"roll_ff_length_ft": f"{-l_p / l_da * v_ft:.1f}", "yaw_ff_length_ft": f"{-n_r / n_dr * v_ft:.1f}",
             "ari": f"{-n_da / n_dr / max(cl_ref, 0.05):.3f}",
             "cl_p": _g(l_p, 3), "cl_da": _g(l_da, 3), "cn_r": _g(n_r, 3), "cn_dr": _g(n_dr, 3),
             "cn_da": _g(n_da / max(cl_ref, 0.05), 3),
             "alpha_attached_min": f"{alpha_lo:.1f}", "alpha_attached_max": f"{alpha_hi:.1f}",
             "cl_attached_min": _g(cl_min, 4), "cl_attached_max": _g(cl_max, 4),
             "cl_protected_max": _g(cl_max / 1.1**2, 4), "cl_protected_min": _g(cl_min / 1.1**2, 4)}
    _, values = constants(thrust_max, ref, v_min, gp, schedule, extra)
    bank_max = min(BANK_MAX_DEG, math.degrees(math.acos(1.0 / n_max)))
    envelope = {"n_g_max": n_max, "n_g_min": n_min, "bank_max_deg": round(bank_max, 1), "thrust_max_n": thrust_max}
    if data is not None:   # the plant names a run that leaves it (outside_model_data, not a stall)
        envelope.update(alpha_data_min_deg=data[0], alpha_data_max_deg=data[1])
    _write_model(folder, name, envelope, defined)
    (folder / "Systems" / f"{SYSTEM_FILE}.xml").write_text(_autopilot_system(values, kp, ki, has_cl))
    Airframe(airframe=folder)   # loads with the designed loops
    lag = thrust_lag_s(folder, ref)   # the thrust step's timing follows it (step_response)
    return {"name": name, "source": str(src), "mass_kg": mass, "wing_area_m2": area, "engines": engines,
            "altitude_m": ALTITUDE_M, "sweep": sweep, "alpha_limits_deg": [alpha_lo, alpha_hi],
            "alpha_limits_added": added_limits, "defined_properties": list(defined),
            "lift_data_alpha_deg": list(data) if data is not None else None,
            "lift_curve": {"cl0": float(cl0), "cl_per_deg": float(slope_cl), "cl_max": float(cl_max),
                           "cl_min": float(cl_min)}, "speed_min_mps": v_min, "speed_max_mps": v_max,
            "design_speeds_mps": list(speeds), "reference_speed_mps": ref, "envelope": envelope,
            "thrust_slope_n_per_throttle": slope, "servo_tau_s": SERVO_TAU_S, "thrust_lag_s": lag,
            "roll_rate_declared_dps": declared, "full_aileron_roll_rate_dps": full_rates,
            "roll_time_constant_s": [-1.0 / a.a_lat[1, 1] for a in lins],
            "design_unit_norm": DESIGN_UNIT_NORM,
            "design": [{k: float(getattr(p, k)) for k in p.__dataclass_fields__} for p in points]}


def resolve_folder(airframe: str | os.PathLike) -> Path:
    """The folder the testbed loads for ``airframe``: a shipped name or a testbed folder as
    :func:`~uavform.plants.jsbsim.airframe.airframe_folder` finds it, a foreign aircraft's
    generated copy (AircraftLoadError with the reason it is refused)."""
    from uavform.plants.jsbsim.airframe import airframe_folder  # noqa: PLC0415 (start-up time: JSBSim)

    folder = airframe_folder(airframe)
    text = os.fspath(airframe)
    shipped = not (os.sep in text or "/" in text or Path(text).is_dir()) and folder.is_dir()
    if shipped or stamp(folder) is not None or source_folder(airframe) is None:
        return folder
    return materialize(airframe)


def roll_physics(airframe) -> dict[float, tuple[float, float]]:
    """design speed -> (roll-mode time constant -1/L_p [s], roll-rate limit the autopilot flies
    [rad/s]) of ``airframe`` (a name or a folder): a foreign aircraft's from its generated
    copy's stamp, a parameter-file airframe's from its design on its linearisation."""
    from uavform.airframes import design  # noqa: PLC0415 (start-up time: JSBSim)
    from uavform.airframes.params import PARAMETER_FILE, derive, load_params  # noqa: PLC0415 (start-up time)

    folder = resolve_folder(airframe)
    info = stamp(folder)
    if info is not None:
        return {v: (tau, pt["roll_rate_max_rps"]) for v, tau, pt in
                zip(info["design_speeds_mps"], info["roll_time_constant_s"], info["design"])}
    if not (folder / PARAMETER_FILE).is_file():
        return {}   # a testbed folder without a parameter file: no design to read
    d = derive(load_params(folder / PARAMETER_FILE))
    out = {}
    for v in d.params.envelope.design_speeds_mps:
        lin = design.linearise(d, v, folder)
        pt = design.design_point(d, lin, design.linearise(d, design.turn_equivalent_speed(v), folder))
        out[v] = (-1.0 / lin.a_lat[1, 1], pt.roll_rate_max_rps)
    return out
