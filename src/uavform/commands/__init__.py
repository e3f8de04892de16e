"""CLI commands that drive the simulation (each module: configure_parser, run_command)."""
