"""The command line's shared option readers: numbers, seeds, tasks, checked once, one message.

Each reads an option's text as ``argparse`` left it and raises
:class:`~hds_pbd.errors.InputError` naming the option and the value, so that every
subcommand words a bad number the same way (the error reaches ``main`` as one line).
"""

from __future__ import annotations

import math
from typing import Any

from hds_pbd.errors import InputError
from hds_pbd.limits import RANGES, check_count

__all__ = ["nonnegative_number", "number", "planner_task_file", "positive_number", "seed_number"]


def number(text: Any, field: str) -> float:
    """The option's value as a float.

    Raises
    ------
    InputError
        ``not a number``, naming ``field`` and the text.
    """
    try:
        return float(str(text))
    except (TypeError, ValueError):
        raise InputError("not a number", field=field, value=str(text)) from None


def positive_number(text: Any, field: str) -> float:
    """The option's value, a finite number > 0."""
    value = number(text, field)
    if not (math.isfinite(value) and value > 0):
        raise InputError("must be finite and > 0", field=field, value=str(text))
    return value


def nonnegative_number(text: Any, field: str) -> float:
    """The option's value, a finite number >= 0."""
    value = number(text, field)
    if not (math.isfinite(value) and value >= 0):
        raise InputError("must be finite and >= 0", field=field, value=str(text))
    return value


def seed_number(text: Any, field: str = "--seed") -> int:
    """A random seed: a whole number within the seeds' range (:data:`hds_pbd.limits.RANGES`)."""
    return check_count(text, field, int(RANGES["seed"].lo), int(RANGES["seed"].hi))


def planner_task_file(text: str | None, field: str = "--task") -> str | None:
    """The planner's task file that ``--task`` names: a task YAML as given, or the
    ``task.yaml`` of a built task directory (``hds-pbd task build``), its model checked
    against the hash the build recorded.

    Raises
    ------
    InputError
        On a directory that is no built task, naming its ``build.json``, key and value.
    """
    if text is None:
        return None
    from pathlib import Path

    if Path(text).is_dir():
        from hds_pbd.contact.task_build import read_task_directory

        return str(read_task_directory(text).files["task"])
    return text
