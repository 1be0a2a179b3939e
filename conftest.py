"""Repository-wide pytest set-up: doctests over src/, but not the ``python -m`` entry point."""

collect_ignore = ["src/scaffscan/__main__.py"]
