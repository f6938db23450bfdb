"""The ``hds-pbd`` command line.

``hds-pbd plan DEMOS.csv --task TASK.yaml`` plans the least-cost event path for a
disposition; ``--all-dispositions`` prints one row per named disposition with exploration
off and on. Every malformed input ends with one line on stderr naming the file, the line or
field and the value, and a non-zero exit status; nothing is printed on stdout then.
"""

from __future__ import annotations

import argparse
import os
import sys
import traceback
from collections.abc import Sequence
from typing import Any, NoReturn

from hds_pbd import __version__
from hds_pbd.cli.demonstrate import add_demonstrate_parser
from hds_pbd.cli.execute import add_execute_parser
from hds_pbd.cli.experiment import add_experiment_parser
from hds_pbd.cli.learn import add_learn_parser
from hds_pbd.cli.monitor import add_monitor_parser
from hds_pbd.cli.plan import add_plan_parser
from hds_pbd.cli.task import add_task_parser
from hds_pbd.errors import InputError

EXIT_INPUT = 2
EXIT_INTERNAL = 3


class HelpFormatter(argparse.HelpFormatter):
    """Help text that states every option's default (where the text does not already)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if (
            "default" in text
            or action.default in (None, False, argparse.SUPPRESS)
            or not (action.option_strings or action.nargs in ("?", "*"))
        ):
            return text
        return text + " (default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr, and whose help shows the
    defaults."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_INPUT, f"{self.prog}: error: {message} (see --help)\n")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="hds-pbd", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action="version", version=f"hds-pbd {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True

    add_plan_parser(sub)
    add_monitor_parser(sub)
    add_learn_parser(sub)
    add_demonstrate_parser(sub)
    add_execute_parser(sub)
    add_experiment_parser(sub)
    add_task_parser(sub)
    return parser


def _fail(message: str, status: int) -> int:
    print(f"hds-pbd: {message}", file=sys.stderr)
    return status


def _internal(e: BaseException) -> int:
    if os.environ.get("HDS_PBD_DEBUG"):
        traceback.print_exc()
    text = " ".join(str(e).split())
    if len(text) > 300:
        text = text[:297] + "..."
    return _fail(
        f"internal error: {type(e).__name__}: {text} (set HDS_PBD_DEBUG=1 for a traceback)",
        EXIT_INTERNAL,
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hds-pbd``; returns the exit status.

    0 on success; 2 for every error of the input or the environment (a bad option or file,
    an output that cannot be written, a full disk, trials that failed for an infrastructure
    reason), with one line on stderr naming the file, the field and the value; 3 only for a
    defect of hds-pbd itself (one line, and a traceback with ``HDS_PBD_DEBUG=1``); 130 on
    Ctrl-C; 141 when stdout's reader went away.
    """
    parser = _build_parser()
    args = parser.parse_args(argv)
    status = 0
    try:
        text = args.run(args)
        if isinstance(text, tuple):  # (text, status): a run that did its work but failed
            text, status = text
    except InputError as e:
        return _fail(f"error: {e}", EXIT_INPUT)
    except KeyboardInterrupt:
        return _fail("interrupted", 130)
    except MemoryError:
        return _fail("error: out of memory (the input is too large for this machine)", EXIT_INPUT)
    except OSError as e:  # the environment: a full disk, a permission, a vanished file
        where = f"{e.filename}: " if getattr(e, "filename", None) else ""
        return _fail(f"error: {where}{e.strerror or e}", EXIT_INPUT)
    except SystemExit as e:  # pydrake (or a library) exiting from inside the work
        return _internal(RuntimeError(f"the simulator exited with status {e.code}"))
    except Exception as e:  # noqa: BLE001 (one line, never a traceback, unless asked)
        return _internal(e)
    try:
        print(text, flush=True)
    except BrokenPipeError:
        # The reader closed the pipe (``hds-pbd monitor ... | head``): no traceback, and
        # none again when Python flushes stdout at exit.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    return status
