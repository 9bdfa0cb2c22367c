"""The ``fusion-slam`` argument parser: the program's options and its commands."""

from __future__ import annotations

import argparse

from fusion_slam.cli import compare, demo, evaluate, localize, paper, run, sweep
from fusion_slam.cli.options import PROG, Parser


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fusion-slam``."""
    parser = Parser(
        prog=PROG,
        description="Particle-filter 2D laser SLAM (rbpf, gmapping, fusion) on logs, bags and "
        "a TurtleBot simulator, with accuracy metrics.",
        epilog="examples:\n"
        "  fusion-slam demo\n"
        "  fusion-slam run intel.clf.bz2 --relations intel.relations --out out/intel\n"
        "  fusion-slam run sim:turtlebot3_house --method gmapping --particles 30\n"
        "  fusion-slam compare sim:turtlebot3_house --methods rbpf,gmapping,fusion --out cmp\n"
        "  fusion-slam sweep intel.clf.bz2 aces.clf.bz2 --methods gmapping,fusion --seeds 0-23\n"
        "  fusion-slam eval out/intel/trajectory.tum --relations intel.relations\n"
        "  fusion-slam localize out/house/map.yaml sim:turtlebot3_house --out loc\n\n"
        "Run 'fusion-slam COMMAND --help' for a command's options.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    from fusion_slam import __version__

    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    commands.required = True
    for command in (demo, run, compare, sweep, paper, evaluate, localize):
        command.add_parser(commands)
    return parser
