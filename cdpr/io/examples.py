"""Built-in robot models, shipped as model files and loadable by name.

- ``sensors2018``: the paper's compliant actuator with its simulation masses, EE1 fixed (the paper's
  data made consistent, docs/model.md).
- ``sensors2018_prototype``: the paper's physical prototype (Section 8): the same with the
  prototype's masses (EE2 plus its encoder's pull, node C).
- ``eight_cable``: an illustrative 8-cable robot around it (r = 2), not from the paper.
- ``two_actuators``: eight_cable's frame with all eight corner cables and two copies of the
  paper's actuator on opposite sides, mirror-symmetric (several actuators on one robot).
- ``cogiro``: CoGiRo (LIRMM/Tecnalia), 8 cables, CASPR's "original" geometry.
- further published geometries, each with its source in the file.
"""

from __future__ import annotations

import difflib
from importlib import resources
from pathlib import Path

from cdpr.errors import InvalidInputError
from cdpr.io.model_file import load, loads
from cdpr.robot import Robot

__all__ = ["example_names", "example_text", "load_example", "load_model"]


def example_names() -> list[str]:
    """Names of the built-in examples."""
    return sorted(
        p.name[: -len(".toml")]
        for p in resources.files("cdpr.io").joinpath("data").iterdir()
        if p.name.endswith(".toml")
    )


def load_example(name: str) -> Robot:
    """Load a built-in example by name.

    Raises
    ------
    InvalidInputError
        If there is no example of that name.

    """
    return loads(example_text(name))


def example_text(name: str) -> str:
    """The model file text of a built-in example, with its per-value source comments.

    Raises
    ------
    InvalidInputError
        If there is no example of that name (the closest name is suggested).
    """
    names = example_names()
    if name not in names:
        raise InvalidInputError("name", name, _unknown_example(name))
    return resources.files("cdpr.io").joinpath("data", f"{name}.toml").read_text(encoding="utf-8")


def _unknown_example(name: str) -> str:
    close = difflib.get_close_matches(name, example_names(), n=1, cutoff=0.5)
    hint = f"did you mean {close[0]!r}? " if close else ""
    return (f"a built-in example name (unknown example {name!r}; {hint}examples: "
            f"{', '.join(example_names())})")


def load_model(model: str | Path | Robot) -> Robot:
    """Return a robot from an example name, a model file path, or a :class:`Robot` (as is).

    Raises
    ------
    InvalidInputError
        If ``model`` is neither an example name nor an existing file.
    ModelFileError
        If the file is not a valid model.

    """
    if isinstance(model, Robot):
        return model
    text = str(model)
    if text in example_names():
        return load_example(text)
    path = Path(text)
    if path.is_file():
        return load(path)
    if path.is_dir():
        raise InvalidInputError("model", text, "a model file (this path is a folder)")
    if path.suffix or len(path.parts) > 1:  # written as a path: say the file is missing
        raise InvalidInputError("model", text, f"an existing model file (file not found: {text})")
    raise InvalidInputError("model", text, "a model file (no file of that name) or "
                            + _unknown_example(text))
