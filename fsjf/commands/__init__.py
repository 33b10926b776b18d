"""CLI subcommands.  Each module exposes ``register(subparsers)``, which adds its parser and
sets ``func`` to a callable ``(args) -> int``; :mod:`fsjf.cli` lists them in ``COMMANDS``."""
