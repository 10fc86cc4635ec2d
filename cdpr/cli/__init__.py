"""The ``cdpr`` command line."""

from cdpr.cli.common import COMMANDS, command
from cdpr.cli.main import build_parser, main

__all__ = [
    "COMMANDS",
    "build_parser",
    "command",
    "main",
]
