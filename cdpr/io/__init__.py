"""Model files and the built-in examples: read, write, validate, load by name."""

from cdpr.io.examples import example_names, example_text, load_example, load_model
from cdpr.io.model_file import dumps, load, loads, robot_from_dict, robot_to_dict, save
from cdpr.io.schema import SCHEMA, Key

__all__ = [
    "SCHEMA",
    "Key",
    "dumps",
    "example_names",
    "example_text",
    "load",
    "load_example",
    "load_model",
    "loads",
    "robot_from_dict",
    "robot_to_dict",
    "save",
]
