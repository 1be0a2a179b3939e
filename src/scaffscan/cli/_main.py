"""The ``scaffscan`` entry point: parse, run the subcommand, report bad input in one line."""

from __future__ import annotations

import sys
from collections.abc import Sequence

from scaffscan.cli._parser import _parser
from scaffscan.errors import ScaffscanError

__all__ = ["main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the exit code (2 for bad input, with one line on stderr)."""
    args = _parser().parse_args(argv)
    try:
        code: int = args.func(args)
    except ScaffscanError as exc:
        print(f"scaffscan: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"scaffscan: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("scaffscan: interrupted", file=sys.stderr)
        return 130
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
