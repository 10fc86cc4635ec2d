"""The ``cdpr`` command line."""

from cdpr.cli.common import (
    COMMANDS,
    add_actuator_argument,
    add_pose_argument,
    command,
    jsonable,
    output_file,
    output_folder,
    pose_from_args,
    progress,
    text,
)
from cdpr.cli.main import (
    build_parser,
    main,
)
from cdpr.cli.model import (
    redundancy_text,
)

__all__ = [
    "COMMANDS",
    "add_actuator_argument",
    "add_pose_argument",
    "build_parser",
    "command",
    "jsonable",
    "main",
    "output_file",
    "output_folder",
    "pose_from_args",
    "progress",
    "redundancy_text",
    "text",
]
