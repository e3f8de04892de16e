"""Command-line entry point. Each command lives in its own module, which provides
``configure_parser(parser)`` and ``run_command(args) -> int``; this file only wires them up
and turns the project's own errors into one line on stderr with a non-zero exit code."""

from __future__ import annotations

import argparse
import importlib
import sys
import traceback

from uavform.errors import UavformError

# command name -> (module, one-line help)
COMMANDS = {
    "run": ("uavform.cli.run", "fly one scenario at one fidelity level"),
    "compare": ("uavform.cli.compare", "fly one scenario at every fidelity level and write a report"),
    "airframe": ("uavform.cli.airframe", "generate an airframe's JSBSim XML from its parameter file"),
    "trim": ("uavform.cli.trim", "trim the JSBSim airframe at a steady flight condition"),
    "autopilot-test": ("uavform.cli.autopilot_test", "step responses of the inner-loop autopilots"),
    "batch": ("uavform.cli.batch", "run a study (many runs) locally or on Dask"),
    "report": ("uavform.cli.report", "write the fidelity-gap report of a finished batch"),
    "export-acmi": ("uavform.cli.export_acmi", "export a run folder as a Tacview ACMI replay"),
}


class _Parser(argparse.ArgumentParser):
    """Usage errors in one line, like every other error; the usage is one ``--help`` away."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {one_line(message)} (see '{self.prog} --help')\n")


def one_line(text) -> str:
    return " ".join(str(text).split())


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser; only ``command``'s module is imported (the others stay unloaded, so a
    command does not pay for JSBSim or matplotlib when it needs neither)."""
    parser = _Parser(
        prog="uavform", description="Flight testbed: the Wang & Xin (2013) formation law at three fidelity levels.")
    parser.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show the full traceback on errors")
        if name == command:
            module = importlib.import_module(module_name)
            module.configure_parser(p)
            p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    try:
        command = next((a for a in argv if not a.startswith("-")), None)
        args = build_parser(command).parse_args(argv)
        return int(args._module.run_command(args) or 0)
    except UavformError as exc:
        if debug:
            traceback.print_exc()
        print(f"uavform: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:  # writing outputs: disk full, permissions, a file where a folder goes
        if debug:
            traceback.print_exc()
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"uavform: error: {where}{one_line(exc.strerror or exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("uavform: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
