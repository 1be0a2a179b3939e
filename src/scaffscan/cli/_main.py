"""Argument parsing, error reporting and the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import scaffscan.pipeline as pipeline
from scaffscan._version import __version__
from scaffscan.errors import InvalidInputError, ScaffscanError
from scaffscan.model import Report

__all__ = ["main"]

_err = Console(stderr=True, highlight=False)


@contextmanager
def _progress(label: str) -> Iterator[Callable[[float], None]]:
    """A transient progress bar on stderr, driven by a fraction-done callback."""
    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeElapsedColumn(),
        console=_err,
        transient=True,
    ) as bar:
        task = bar.add_task(label, total=1.0)
        yield lambda fraction: bar.update(task, completed=min(max(fraction, 0.0), 1.0))


def _out() -> Console:
    return Console(highlight=False)


# ---------------------------------------------------------------------------------- commands
def _cmd_demo(args: argparse.Namespace) -> int:
    from scaffscan.evaluate import render_table

    t0 = time.perf_counter()
    with _progress("simulating, scanning and inspecting the demo site") as tick:
        res = pipeline.demo(args.out, rng=args.seed, progress=tick)
    con = _out()
    stair = f" and {res.n_stair_bays} stair bay" if res.n_stair_bays else ""
    con.print(
        f"[bold]scaffscan demo[/bold]: a scaffold of {res.n_bays} bays{stair}, "
        f"{res.n_lifts} lifts, scanned from terrestrial stations at site-grid coordinates"
    )
    con.print(f"  cloud   {res.cloud_path}  ({res.n_points:,} points)")
    con.print(f"  truth   {res.truth_path}")
    con.print(f"  report  {res.report_path}  (inspected in {res.inspect_seconds:.1f} s)")
    con.print(render_table(res.evaluation, title="as-built report vs the simulator's truth"))
    for d in res.defects:
        where = " ".join(f"{k} {d[k]}" for k in ("bay", "lift") if d.get(k) is not None)
        con.print(f"  injected defect: {d['defect']} ({where}, the truth's bay numbering)")
    _print_findings(con, res.report)
    if "compliance" in res.report.extra:
        _print_compliance(con, res.report.extra["compliance"])
    con.print(
        f"  round-trip error {res.round_trip_error * 1000:.3f} mm; "
        f"{time.perf_counter() - t0:.1f} s in all; compare them yourself with\n"
        f"  scaffscan evaluate {res.report_path} {res.truth_path}"
    )
    return 0


def _cmd_info(args: argparse.Namespace) -> int:
    s = pipeline.describe_cloud(args.file)
    if args.json:
        print(json.dumps(s.to_dict()))
        return 0
    con = _out()
    con.print(f"[bold]{s.path}[/bold]  ({s.format})")
    con.print(f"  points   {s.n_points:,}")
    if s.bounds:
        lo, hi = s.bounds
        ranges = (f"{a:.3f}..{b:.3f}" for a, b in zip(lo, hi, strict=True))
        con.print("  bounds   " + "  ".join(ranges))
        ext = [b - a for a, b in zip(lo, hi, strict=True)]
        con.print("  extent   " + " x ".join(f"{e:.3f}" for e in ext) + " m")
    fields = ", ".join(
        f"{k} ({v['dtype']}{'×' + str(v['shape'][0]) if v['shape'] else ''})"
        for k, v in s.fields.items()
    )
    con.print(f"  fields   {fields or 'none'}")
    if s.spacing is not None:
        con.print(f"  spacing  {s.spacing * 1000:.1f} mm median to the nearest neighbour")
    if s.points_per_m3 is not None:
        con.print(f"  density  {s.points_per_m3:,.0f} points per m³ of the bounding box")
    if s.note is not None:
        con.print(f"  note     {s.note}")
    return 0


def _cmd_synth(args: argparse.Namespace) -> int:
    offset = tuple(args.offset) if args.offset else (0.0, 0.0, 0.0)
    if args.site_grid:
        offset = (835000.0, 817000.0, offset[2])
    t0 = time.perf_counter()
    with _progress(f"simulating a {args.scanner.upper()} scan") as tick:
        scan, cloud_path, truth_path = pipeline.synth(
            args.out,
            n_bays=args.bays,
            n_lifts=args.lifts,
            defects=args.defect or (),
            scanner=args.scanner,
            stair=not args.no_stair,
            clutter=not args.no_clutter,
            noise=args.noise,
            resolution_deg=args.resolution,
            yaw_deg=args.yaw,
            tilt_deg=args.tilt,
            offset=offset,
            rng=args.seed,
            progress=tick,
        )
    con = _out()
    con.print(f"wrote {cloud_path} ({len(scan.cloud):,} points) and {truth_path}")
    if scan.truth.metadata.get("stations"):
        con.print(f"  scanner stations in {pipeline.stations_path_for(cloud_path)} (--stations)")
    injected = scan.truth.metadata.get("defects", [])
    for d in injected:
        where = " ".join(f"{k} {d[k]}" for k in ("bay", "lift") if d.get(k) is not None)
        con.print(f"  defect {d['defect']} {where}".rstrip())
    con.print(f"  {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_inspect(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    with _progress("inspecting") as tick:
        report, path = pipeline.inspect_file(
            args.scan,
            args.out,
            units=args.units,
            rules=None if args.no_rules else args.rules,
            design=args.design,
            design_units=args.design_units,
            tolerances=_tolerance_args(args.tolerance),
            stations=args.stations,
            rng=args.seed,
            progress=tick,
        )
    con = _out()
    model = report.model
    con.print(f"[bold]{args.scan}[/bold]: {len(model)} components, {len(model.bays)} bays")
    table = Table()
    table.add_column("component kind")
    table.add_column("found", justify="right")
    for name, n in model.counts().items():
        table.add_row(name, str(n))
    con.print(table)
    if "rules" in report.extra:
        _print_findings(con, report)
    if "compliance" in report.extra:
        _print_compliance(con, report.extra["compliance"])
    for note in report.extra.get("notes", []):
        _err.print(f"scaffscan: note: {note}")
    con.print(f"  wrote {path}; {time.perf_counter() - t0:.1f} s")
    return 0


def _tolerance_args(items: Sequence[str] | None) -> dict[str, float] | None:
    """``NAME=VALUE`` pairs from ``--tolerance`` as a mapping (names are checked later)."""
    if not items:
        return None
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            sep = ""
        if not sep or not name.strip():
            raise InvalidInputError(
                f"--tolerance {item!r}: expected NAME=VALUE in metres or degrees, "
                "e.g. --tolerance position=0.05"
            )
    return out


_VERDICT_COLOUR = {
    "present": "green",
    "deviates": "yellow",
    "missing": "red",
    "not_observed": "cyan",
    "extra": "magenta",
}


def _print_compliance(con: Console, section: dict[str, Any]) -> None:
    """The alignment, the study's table per kind, then one line per item that is not present."""
    mirrored = " [yellow]mirrored[/yellow]" if section["mirrored"] else ""
    con.print(
        f"[bold]design compliance[/bold] against {section['design'].get('path') or 'the design'}: "
        f"aligned on {section['n_inliers']} of {section['n_design_uprights']} uprights, "
        f"rmse {1000 * section['rmse']:.1f} mm{mirrored}"
    )
    for warning in section.get("warnings", []):
        _err.print(f"scaffscan: warning: {warning}")
    table = Table()
    names = (
        "kind",
        "design",
        "detected",
        "matched",
        "present",
        "deviates",
        "missing",
        "not_observed",
        "extra",
    )
    for name in names:
        table.add_column(name.replace("_", " "), justify="left" if name == "kind" else "right")
    for row in section["summary"]:
        table.add_row(*(str(row[n]) for n in names))
    con.print(table)
    for item in section["items"]:
        status = item["status"]
        if status == "present":
            continue
        colour = _VERDICT_COLOUR.get(status, "white")
        name = item["design_id"] or item["as_built"] or ""
        where = " ".join(
            x
            for x in (
                item.get("bay") or "",
                "" if item.get("lift") is None else f"lift {item['lift']}",
            )
            if x
        )
        con.print(
            f"  [{colour}]{status:<12}[/{colour}] {item['kind']:<10} {name:<8} {where:<10} "
            f"{item.get('message', '')}"
        )


def _print_findings(con: Console, report: Report) -> None:
    """One line per finding (severity, code, where, message, clause), then the bay summary."""
    pack = report.extra["rules"]
    n = len(report.findings)
    con.print(f"[bold]safety findings[/bold] against {pack['name']}: {n or 'none'}")
    colour = {"critical": "red", "major": "yellow", "minor": "cyan", "info": "dim"}
    for f in report.findings:
        where = " ".join(x for x in (f.bay or "", "" if f.lift is None else f"lift {f.lift}") if x)
        sev = f.severity.value
        con.print(
            f"  [{colour[sev]}]{sev:<8}[/{colour[sev]}] {f.defect:<20} {where:<10} "
            f"{f.message} [dim]({f.clause})[/dim]"
        )
    s = report.extra["status"]["summary"]
    con.print(
        f"  bays: {s['safe']} safe, {s['unsafe']} unsafe, {s['not_observed']} not observed"
        + (
            " (not observed: the scan did not cover it; inspect it in person or rescan)"
            if s["not_observed"]
            else ""
        )
    )


def _cmd_rules(args: argparse.Namespace) -> int:
    from scaffscan.rules import PACKS, RULES, load_rules

    con = _out()
    if args.pack is None:
        table = Table(title="built-in rule packs (scaffscan inspect --rules ID)")
        table.add_column("id")
        table.add_column("jurisdiction and rules")
        for pid, text in PACKS.items():
            table.add_row(pid, text)
        con.print(table)
        return 0
    pack = load_rules(args.pack)
    table = Table(title=f"{pack.name} ({pack.origin})")
    for col in ("rule", "clause", "value", "verified", "what it checks"):
        table.add_column(col)
    for lim in pack.limits.values():
        parts = []
        if lim.min is not None:
            parts.append(f">= {lim.show(lim.min)}")
        if lim.max is not None:
            parts.append(f"<= {lim.show(lim.max)}")
        if lim.value is not None:
            parts.append(lim.show(lim.value))
        table.add_row(
            lim.rule,
            lim.clause,
            ", ".join(parts),
            "yes" if lim.verified else "no",
            RULES[lim.rule].title,
        )
    con.print(table)
    left = pack.not_applied()
    if left:
        con.print(f"  not applied by this pack: {', '.join(left)}")
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    with _progress("reading the design"):
        res, path = pipeline.design(args.drawings, args.out, units=args.units, recover=args.recover)
    con = _out()
    m = res.model
    con.print(f"[bold]design[/bold] from {', '.join(args.drawings)}: {len(m)} components, "
              f"{len(m.bays)} bays")  # fmt: skip
    table = Table()
    table.add_column("component kind")
    table.add_column("designed", justify="right")
    for name, n in m.counts().items():
        table.add_row(name, str(n))
    con.print(table)
    for c in m.of_kind("stair"):
        con.print(f"  stair {c.id}: {getattr(c.shape, 'n_steps', '?')} steps")
    for problem in res.problems:
        _err.print(f"scaffscan: note: not read: {problem}")
    con.print(f"  wrote {path}; {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_evaluate(args: argparse.Namespace) -> int:
    from scaffscan.evaluate import render_error_table, render_table

    ev = pipeline.evaluate_report(args.report, args.truth, cloud_path=args.cloud)
    if args.json:
        print(json.dumps(ev.to_dict()))
        return 0
    con = _out()
    con.print(render_table(ev))
    con.print(render_error_table(ev))
    return 0


# ---------------------------------------------------------------------------------- parser
def _parser() -> argparse.ArgumentParser:
    """The ``scaffscan`` parser: one function below adds each subcommand, in the help's order."""
    p = argparse.ArgumentParser(
        prog="scaffscan",
        description="Inspect steel scaffolds from 3D scans and check them against their design "
        "and the safety rules.",
    )
    p.add_argument("--version", action="version", version=f"scaffscan {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_demo(sub)
    _add_info(sub)
    _add_synth(sub)
    _add_inspect(sub)
    _add_rules(sub)
    _add_design(sub)
    _add_evaluate(sub)
    return p


def _add_demo(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``demo`` subcommand and its arguments."""
    p = sub.add_parser(
        "demo",
        help="simulate a site, scan it, inspect it and score the inspection against the truth",
        description="Generate a scaffold site, scan it with simulated terrestrial stations, "
        "write the cloud and its ground truth, read the cloud back, inspect it (without the "
        "simulator's labels) and print precision / recall / F1 per component kind.",
    )
    p.add_argument("--out", default="scaffscan-demo", help="output folder (default: %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: %(default)s)")
    p.set_defaults(func=_cmd_demo)


def _add_info(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``info`` subcommand and its arguments."""
    p = sub.add_parser(
        "info",
        help="point count, bounds, fields and density of a cloud",
        description="Read a point cloud (LAS/LAZ, PLY, PCD, E57, XYZ/PTS/CSV/TXT) and "
        "summarise it.",
    )
    p.add_argument("file", help="the point-cloud file")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_info)


def _add_synth(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``synth`` subcommand and its arguments."""
    p = sub.add_parser(
        "synth",
        help="simulate a scaffold site and its scan, with known truth",
        description="Generate a system scaffold in a site, optionally inject defects, scan it "
        "(terrestrial stations or a SLAM walk) and write the cloud plus OUT.truth.json, the "
        "ground-truth model in the report schema.",
    )
    p.add_argument("--bays", type=int, default=5, help="bays along the façade (default: 5)")
    p.add_argument("--lifts", type=int, default=2, help="lifts / working levels (default: 2)")
    p.add_argument(
        "--defect",
        action="append",
        metavar="NAME",
        help="inject a defect (repeatable): missing_platform, tilted_platform, oversized_bay, "
        "missing_toe_board, missing_guardrail, missing_brace, upright_out_of_plumb, "
        "extra_stair_step, missing_stair_step",
    )
    p.add_argument("--scanner", choices=("tls", "slam"), default="tls", help="default: tls")
    p.add_argument("--noise", type=float, help="range noise sigma, metres")
    p.add_argument("--resolution", type=float, help="angular step, degrees")
    p.add_argument("--yaw", type=float, default=0.0, help="yaw of the delivered cloud, degrees")
    p.add_argument("--tilt", type=float, default=0.0, help="tilt of the whole cloud, degrees")
    p.add_argument("--offset", type=float, nargs=3, metavar=("X", "Y", "Z"), help="metres")
    p.add_argument(
        "--site-grid", action="store_true", help="deliver at site-grid coordinates (835000, 817000)"
    )
    p.add_argument("--no-stair", action="store_true", help="no stair bay")
    p.add_argument("--no-clutter", action="store_true", help="no material stacks or people")
    p.add_argument("--seed", type=int, default=None, help="random seed")
    p.add_argument("--out", required=True, help="cloud file to write, e.g. site.las")
    p.set_defaults(func=_cmd_synth)


def _add_inspect(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``inspect`` subcommand and its arguments."""
    p = sub.add_parser(
        "inspect",
        help="extract the as-built scaffold from a scan and write report.json",
        description="Level and clean the scan, find tubes and their roles, bays and lifts, "
        "platforms, toe-boards and stairs, check them against a rule pack, and write "
        "OUT/report.json (schema scaffscan.report/1, coordinates in the scan's frame) with the "
        "findings and each bay's status (safe, unsafe or not observed).",
    )
    p.add_argument("scan", help="the point-cloud file")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument(
        "--units",
        choices=tuple(pipeline.UNITS),
        default="m",
        help="length unit of the scan (default: m)",
    )
    p.add_argument(
        "--rules",
        default="en",
        metavar="PACK",
        help="rule pack: en, osha, hk, kr, or a .toml pack file (default: en; list them with "
        "'scaffscan rules')",
    )
    p.add_argument("--no-rules", action="store_true", help="extract only; run no safety rule")
    p.add_argument(
        "--design",
        nargs="+",
        metavar="DESIGN",
        help="check the scan against its design: design.json, a DXF, an IFC, or one drawing "
        "sheet or up to three view images (several designs of one scaffold are checked to agree)",
    )
    p.add_argument(
        "--design-units",
        choices=tuple(pipeline.UNITS),
        help="length unit of the design where it is not metres (a DXF without units, a model "
        "in millimetres)",
    )
    p.add_argument(
        "--tolerance",
        action="append",
        metavar="NAME=VALUE",
        help="a compliance tolerance, e.g. position=0.05 (m) or orientation_deg=2; repeatable; "
        "see docs/compliance.md for the names and defaults",
    )
    p.add_argument(
        "--stations",
        metavar="FILE",
        help="with --design: where the terrestrial scanner stood, a text file of x y z per line "
        "(scan frame and units); a place no station could see is not_observed, never missing",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.set_defaults(func=_cmd_inspect)


def _add_rules(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``rules`` subcommand and its arguments."""
    p = sub.add_parser(
        "rules",
        help="list the built-in rule packs, or the rules and values of one",
        description="Without PACK, list the built-in rule packs; with PACK (an id or a .toml "
        "file), check it and print each rule's clause, value and whether it was verified.",
    )
    p.add_argument("pack", nargs="?", help="a pack id (en, osha, hk, kr) or a .toml file")
    p.set_defaults(func=_cmd_rules)


def _add_design(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``design`` subcommand and its arguments."""
    p = sub.add_parser(
        "design",
        help="read a design (drawings, DXF, IFC) into design.json",
        description="Read the approved design: one drawing sheet (front, side and plan views) "
        "or up to three view images, a DXF (2D views or a 3D model) or an IFC, into a 3D design "
        "model written as design.json (schema scaffscan.report/1, source design; the design "
        "frame: metres, origin at the scaffold's minimum corner, x along the facade, z up).",
    )
    p.add_argument("drawings", nargs="+", help="SHEET.png [SIDE.png PLAN.png], DESIGN.dxf or .ifc")
    p.add_argument("--out", required=True, help="design.json to write (or a folder)")
    p.add_argument(
        "--units",
        choices=("mm", "cm", "m", "in", "ft"),
        help="length unit of a DXF that does not declare one",
    )
    p.add_argument(
        "--recover",
        action="store_true",
        help="keep going past what cannot be read and list it (strict by default)",
    )
    p.set_defaults(func=_cmd_design)


def _add_evaluate(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``evaluate`` subcommand and its arguments."""
    p = sub.add_parser(
        "evaluate",
        help="precision, recall and F1 per kind, and geometric errors, of a report vs truth",
        description="Match the components of REPORT to those of TRUTH (both report.json "
        "documents in one frame) and print precision / recall / F1 per kind and the geometric "
        "errors. Truth components the scan did not see are left out when the scan is found.",
    )
    p.add_argument("report", help="the as-built report.json")
    p.add_argument("truth", help="the truth (e.g. site.truth.json)")
    p.add_argument("--cloud", help="the scan, to leave out truth components it did not see")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_evaluate)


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
