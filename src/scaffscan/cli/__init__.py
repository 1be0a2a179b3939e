"""The ``scaffscan`` command line: thin subcommands over :mod:`scaffscan.pipeline`."""

from scaffscan.cli._main import main

__all__ = ["main"]
