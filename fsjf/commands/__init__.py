"""CLI subcommands, one module each.  Each module exposes ``register(subparsers)``, which
adds its parser and sets ``func`` to a callable ``(args) -> int``; :mod:`fsjf.cli` finds
every module of this package by itself, so adding a command is adding a module."""
