"""The ``cdpr`` command line."""

from cdpr.cli.common import (
    COMMANDS,
    add_actuator_argument,
    add_pose_argument,
    command,
    jsonable,
    pose_from_args,
    text,
)
from cdpr.cli.main import (
    build_parser,
    main,
)

__all__ = [
    "COMMANDS",
    "add_actuator_argument",
    "add_pose_argument",
    "build_parser",
    "command",
    "jsonable",
    "main",
    "pose_from_args",
    "text",
]
