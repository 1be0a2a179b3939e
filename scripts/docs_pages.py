"""The documentation pages made from their one source: the CLI parser, the rule packs, the
benchmark results.

``pages()`` returns ``{path under docs/: markdown}``; the MkDocs hook (scripts/mkdocs_hooks.py)
adds them to the site at build time, so that a page can never disagree with ``scaffscan --help``,
a pack's TOML or a benchmark's result file. ``python scripts/docs_pages.py PAGE`` prints one.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "benchmarks" / "results"
BENCHMARKS = (
    "bench_inspect",
    "bench_rules",
    "bench_sheeting",
    "bench_design",
    "bench_design_sweep",
    "bench_compliance",
    "bench_bev",
    "bench_fuzz",
    "bench_segment",
    "bench_register",
    "bench_large",
)
"""The benchmarks whose result tables are published (each writes ``results/NAME.md``)."""
HELP_COLUMNS = "100"
"""The width the command help is wrapped to on the pages."""


def _subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}


def _help(parser: argparse.ArgumentParser) -> str:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_COLUMNS
    try:
        return parser.format_help()
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old


def command_page() -> str:
    """Every command's ``--help``, exactly as the CLI prints it."""
    from scaffscan.cli._parser import _parser

    parser = _parser()
    out = [
        "# Commands",
        "",
        "Each section is the command's own `--help` (this page is made from the CLI's parser).",
        "Bad input gives one line on stderr naming the file, the problem and the fix, and exit",
        "code 2; nothing is half-written.",
        "",
        "```text",
        _help(parser).rstrip(),
        "```",
        "",
    ]
    for name, sub in _subcommands(parser).items():
        out += [f"## scaffscan {name}", "", "```text", _help(sub).rstrip(), "```", ""]
    return "\n".join(out)


def _value(lim: object) -> str:
    parts = []
    for key, sign in (("min", ">= "), ("max", "<= "), ("value", "")):
        v = getattr(lim, key)
        if v is not None:
            parts.append(sign + lim.show(v))  # type: ignore[attr-defined]
    sizes = getattr(lim, "sizes", ())
    if sizes:
        parts.append("sizes " + ", ".join(lim.show(s) for s in sizes))  # type: ignore[attr-defined]
    return ", ".join(parts) or "-"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ") or "-"


def pack_page(pack_id: str) -> str:
    """One built-in rule pack: its source and every rule's clause, value, source and status."""
    from scaffscan.rules import RULES, load_rules

    pack = load_rules(pack_id)
    out = [
        f"# Rule pack `{pack.id}`: {pack.name}",
        "",
        f"- jurisdiction: {pack.jurisdiction}",
        f"- source: {pack.source}",
        f"- version: {pack.version or '-'}",
        "",
    ]
    if pack.note:
        out += [pack.note, ""]
    out += [
        f"Use it with `scaffscan inspect SCAN --rules {pack.id}`; `scaffscan rules {pack.id}`",
        "prints the same table. Values are shown in the unit the pack gives them in; *verified*",
        "says whether the value was checked against the clause itself.",
        "",
        "| rule | what it checks | clause | value | source | verified | note |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for lim in pack.limits.values():
        out.append(
            f"| `{lim.rule}` | {_cell(RULES[lim.rule].title)} | {_cell(lim.clause)} | "
            f"{_cell(_value(lim))} | {_cell(lim.source)} | {'yes' if lim.verified else 'no'} | "
            f"{_cell(lim.note)} |"
        )
    left = pack.not_applied()
    out += ["", f"Not applied by this pack: {', '.join(f'`{r}`' for r in left)}." if left else ""]
    return "\n".join(out).rstrip() + "\n"


def benchmark_page(name: str) -> str:
    """A benchmark's result tables, as the benchmark wrote them."""
    return (RESULTS / f"{name}.md").read_text(encoding="utf-8")


def pages() -> dict[str, str]:
    """Every generated page, by its path under ``docs/``."""
    from scaffscan.rules import PACKS

    out = {"commands.md": command_page()}
    out.update({f"packs/{pid}.md": pack_page(pid) for pid in PACKS})
    out.update({f"benchmarks/{b}.md": benchmark_page(b) for b in BENCHMARKS})
    return out


if __name__ == "__main__":
    all_pages = pages()
    if len(sys.argv) != 2 or sys.argv[1] not in all_pages:
        print(f"usage: docs_pages.py PAGE; one of {', '.join(all_pages)}", file=sys.stderr)
        sys.exit(2)
    print(all_pages[sys.argv[1]], end="")
