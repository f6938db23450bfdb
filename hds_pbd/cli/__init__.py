"""The ``hds-pbd`` command line: one module per subcommand, one parser, shared options.

Modules
-------
main
    ``main`` and the parser (every error one line on stderr, exit status 2 or 3).
options
    The shared readers of numbers and seeds.
plan, learn, monitor, demonstrate, execute, experiment, task
    One subcommand each: ``add_<name>_parser`` and the function that runs it.
"""

from hds_pbd.cli.main import EXIT_INPUT, EXIT_INTERNAL, HelpFormatter, _build_parser, main
from hds_pbd.cli.plan import format_plan, plan_json

__all__ = [
    "EXIT_INPUT",
    "EXIT_INTERNAL",
    "HelpFormatter",
    "_build_parser",
    "format_plan",
    "main",
    "plan_json",
]
