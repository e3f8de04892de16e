"""The CLI commands, one module each (``configure_parser(parser)``, ``run_command(args)``);
the work itself lives in the modules they import."""

import argparse


def seed(text: str) -> int:
    """An argparse type for ``--seed``: the non-negative integer a scenario's ``seed`` is
    (numpy's SeedSequence rejects a negative one deep inside the run)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"an integer (got {text!r})") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"a non-negative integer (got {value})")
    return value
