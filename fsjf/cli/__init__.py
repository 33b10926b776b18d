"""The ``fsjf`` command line: the entry point, the shared options, one module per subcommand.

- :mod:`~fsjf.cli.main`: the parser and ``main(argv) -> int``;
- :mod:`~fsjf.cli.options`: option groups shared by the subcommands (robot, state, failure);
- ``*_cmd`` modules: one subcommand each (``info``, ``indices``, ``global``, ``run``, ...).
"""

from fsjf.cli.main import get_argument_parser, main

__all__ = ["get_argument_parser", "main"]
