"""Argument parsing, error reporting and the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.table import Table

import scaffscan.pipeline as pipeline
from scaffscan._version import __version__
from scaffscan.errors import InvalidInputError, ScaffscanError
from scaffscan.model import Report
from scaffscan.synth import SCAN_PLANS

__all__ = ["main"]

_err = Console(stderr=True, highlight=False)


_INSPECT_STAGES = (
    (0.3, "levelled and cleaned the cloud"),
    (0.6, "fitted the tubes"),
    (0.85, "roles, bays, platforms and toe-boards"),
    (1.0, "base plates, stairs and coverage"),
)
"""The inspection's stages, by the fraction of the work done when each ends."""


@contextmanager
def _progress(
    label: str, *, quiet: bool = False, stages: Sequence[tuple[float, str]] = ()
) -> Iterator[Callable[[float], None]]:
    """A transient progress bar on stderr, driven by a fraction-done callback, and a line with
    the time of each of ``stages`` as it ends; nothing when ``quiet`` or when stderr is not a
    terminal."""
    if quiet or not _err.is_terminal:
        yield lambda fraction: None
        return
    pending = list(stages)
    last = [time.perf_counter()]

    def said(fraction: float) -> None:
        while pending and fraction >= pending[0][0] - 1e-9:
            now = time.perf_counter()
            _err.print(f"  {pending.pop(0)[1]} ({now - last[0]:.1f} s)")
            last[0] = now

    with Progress(
        TextColumn("{task.description}"),
        BarColumn(),
        TextColumn("{task.percentage:>3.0f}%"),
        TimeElapsedColumn(),
        console=_err,
        transient=True,
    ) as bar:
        task = bar.add_task(label, total=1.0)

        def tick(fraction: float) -> None:
            bar.update(task, completed=min(max(fraction, 0.0), 1.0))
            said(fraction)

        yield tick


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
            scan_plan=args.scan_plan,
            plan=args.plan,
            side_bays=args.side_bays,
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


def _written(quiet: bool) -> Callable[[str, Any, float], None]:
    """Says each output file as it is written (on a terminal, unless quiet)."""

    def say(fmt: str, path: Any, seconds: float) -> None:
        if not quiet and _err.is_terminal:
            _err.print(f"  wrote {path} ({fmt}, {seconds:.1f} s)")

    return say


def _summary(report: Report, path: Any, outputs: dict[str, str], seconds: float) -> dict[str, Any]:
    from scaffscan.report import verdict

    v = verdict(report)
    return {
        "report": str(path),
        "verdict": v.verdict,
        "bays": {
            "total": v.n_bays,
            "safe": v.n_safe,
            "unsafe": v.n_unsafe,
            "not_observed": v.n_not_observed,
        },
        "components": report.model.counts(),
        "findings": len(report.findings),
        "outputs": outputs,
        "notes": list(report.extra.get("notes", [])),
        "seconds": round(seconds, 2),
    }


def _cmd_inspect(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    quiet = args.quiet or args.json
    formats = pipeline.parse_formats(args.formats)
    with _progress("inspecting", quiet=quiet, stages=_INSPECT_STAGES) as tick:
        report, path = pipeline.inspect_file(
            args.scan,
            args.out,
            units=args.units,
            rules=None if args.no_rules else args.rules,
            design=args.design,
            design_units=args.design_units,
            tolerances=_tolerance_args(args.tolerance),
            stations=args.stations,
            level=args.level,
            rng=args.seed,
            progress=tick,
            formats=formats,
            on_written=_written(quiet),
        )
    outputs = {f: str(path.parent / pipeline.FILE_NAMES[f]) for f in formats}
    if args.json:
        print(json.dumps(_summary(report, path, outputs, time.perf_counter() - t0)))
        return 0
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
    extra = "".join(f", {Path(p).name}" for p in outputs.values())
    con.print(f"  wrote {path}{extra}; {time.perf_counter() - t0:.1f} s")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from scaffscan.io import read_cloud, read_report

    t0 = time.perf_counter()
    fmt = pipeline.parse_formats(args.to)
    if len(fmt) != 1:
        raise InvalidInputError(f"--to {args.to}: give one format; --formats takes several")
    report = read_report(args.report)
    target = Path(args.out)
    pipeline.check_out_dir(target.parent if str(target.parent) else ".")
    cloud_path = args.cloud
    if cloud_path is None and fmt[0] in ("las", "html", "glb") and report.input is not None:
        given = Path(report.input.path)
        beside = Path(args.report).parent / given.name
        found = [p for p in (given, beside) if p.is_file()]
        cloud_path = str(found[0]) if found else None
    if cloud_path is None and fmt[0] in pipeline.NEEDS_CLOUD:
        raise InvalidInputError(
            f"{args.report}: a labelled cloud needs the scan and its input file was not found; "
            "pass --cloud SCAN"
        )
    cloud = None
    if cloud_path is not None:
        cloud = read_cloud(cloud_path)
        if args.units != "m":
            cloud = cloud.with_xyz(cloud.xyz * pipeline.UNITS[args.units])
    written = pipeline.write_output(report, fmt[0], target, cloud=cloud, rng=args.seed)
    if args.json:
        print(json.dumps({"format": fmt[0], "out": str(written), "cloud": cloud_path}))
    else:
        _out().print(f"wrote {written} ({fmt[0]}); {time.perf_counter() - t0:.1f} s")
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
    hidden = report.extra["status"].get("judged", {}).get("hidden_by", [])
    if hidden:
        con.print(
            f"  [cyan]sheeting {', '.join(hidden)} hides part of the scaffold[/cyan]: nothing "
            "behind it was judged; inspect it in person"
        )
    unmodelled = report.extra["status"].get("judged", {}).get("unmodelled_uprights", 0)
    if unmodelled:
        con.print(
            f"  [yellow]{unmodelled} upright(s) outside every bay[/yellow]: a part of the "
            "scaffold was not modelled and nothing there was judged (see the notes)"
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
        _err.print(f"scaffscan: note: not read: {problem}", soft_wrap=True)
    for warning in res.warnings:
        _err.print(f"scaffscan: warning: {warning}", soft_wrap=True)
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


def _deviation_text(key: str, value: Any) -> str:
    """``length +0.120`` (signed: new minus old), ``distance 0.210``, ``evidence surroundings``."""
    if not isinstance(value, float):
        return f"{key} {value}"
    return f"{key} {value:+.3f}" if key in ("length", "width", "diameter") else f"{key} {value:.3f}"


def _cmd_diff(args: argparse.Namespace) -> int:
    ch = pipeline.diff(args.old, args.new, out=args.out)
    if args.json:
        print(json.dumps(ch.to_dict()))
        return 0
    con = _out()
    counts = ", ".join(f"{n} {name}" for name, n in ch.counts().items())
    # one line, never broken at the terminal's width (long paths would split the counts)
    con.print(f"[bold]changes[/bold] from {args.old} to {args.new}: {counts}; "
              f"{ch.n_unchanged} unchanged", soft_wrap=True)  # fmt: skip
    for warning in ch.warnings:
        _err.print(f"scaffscan: warning: {warning}", soft_wrap=True)
    table = Table(title="components (new scan's frame)")
    for col in ("bay", "lift", "change", "kind", "old id", "new id", "location (m)", "deviation"):
        table.add_column(col)
    order = sorted(ch.changes, key=lambda c: (c.bay or "~", c.lift or 0, c.change))
    for c in order:
        dev = ", ".join(_deviation_text(k, v) for k, v in c.deviation.items())
        loc = "(" + ", ".join(f"{v:.2f}" for v in c.location) + ")"
        table.add_row(c.bay or "-", "-" if c.lift is None else str(c.lift), c.change, c.kind,
                      c.old_id or "-", c.new_id or "-", loc, dev)  # fmt: skip
    con.print(table)
    if ch.findings:
        ft = Table(title="findings")
        for col in ("bay", "lift", "change", "rule", "severity", "message"):
            ft.add_column(col)
        for f in sorted(ch.findings, key=lambda f: (f.bay or "~", f.lift or 0, f.change)):
            ft.add_row(f.bay or "-", "-" if f.lift is None else str(f.lift), f.change, f.rule,
                       f.severity, f.message)  # fmt: skip
        con.print(ft)
    if args.out:
        con.print(f"  wrote {args.out}")
    return 0


def _cmd_register(args: argparse.Namespace) -> int:
    with _progress("registering", quiet=args.quiet) as tick:
        reg = pipeline.register(
            args.scans, out=args.out, poses=args.poses, e57=args.e57, progress=tick
        )
    if args.json:
        print(json.dumps(reg.to_dict(), allow_nan=False))
        return 0
    con = _out()
    table = Table(title=f"station poses (frame of station {reg.reference})")
    for col in ("station", "file", "x (m)", "y (m)", "z (m)", "yaw (deg)"):
        table.add_column(col)
    names = [Path(n).name for n in args.scans]
    if len(names) != len(reg.poses):  # a file held several scans
        names = [f"scan {i}" for i in range(len(reg.poses))]
    doc = reg.to_dict(names)
    for st in doc["stations"]:
        x, y, z = st["position"]
        table.add_row(str(st["station"]), st["file"], f"{x:.3f}", f"{y:.3f}", f"{z:.3f}",
                      f"{st['yaw_deg']:.3f}")  # fmt: skip
    con.print(table)
    pt = Table(title="pairs")
    for col in ("pair", "overlap", "residual (mm)", "conflict", "used"):
        pt.add_column(col)
    for pr in reg.pairs:
        rms = "-" if not pr.rmse < float("inf") else f"{1000 * pr.rmse:.1f}"
        pt.add_row(f"{pr.a}-{pr.b}", f"{100 * pr.overlap:.0f} %", rms,
                   f"{100 * pr.conflict:.1f} %", "yes" if pr.used else "no")  # fmt: skip
    con.print(pt)
    wrote = [args.out, *(f for f in (args.poses, args.e57) if f)]
    con.print(f"  wrote {', '.join(wrote)}")
    return 0


def _cmd_bev(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    with _progress("judging the scaffold units from the bird's-eye view") as tick:
        res, js, png = pipeline.bev_file(
            args.scan,
            args.out,
            inspect_scan=not args.no_inspect,
            units=args.units,
            rules=args.rules,
            rng=args.seed,
            progress=tick,
        )
    if args.json:
        print(json.dumps(res.to_dict()))
        return 0
    con = _out()
    n = res.summary()
    con.print(
        f"[bold]{len(res.units)} units[/bold]: {n['safe']} safe, {n['unsafe']} unsafe, "
        f"{n['not_observed']} not observed ({time.perf_counter() - t0:.1f} s)"
    )
    for d in res.units_dicts():
        insp = f"  inspection {d['inspection_status']}" if d["inspection_status"] else ""
        con.print(
            f"  {d['id']:>4} {d['x']:9.2f} {d['y']:9.2f}  {d['status']:<12} {d['reason']}{insp}"
        )
    for d in res.disagreements:
        con.print(
            f"  [yellow]disagreement[/yellow] {d['unit']}: bev {d['bev']}, "
            f"inspection {d['inspection']} ({', '.join(d['inspection_findings']) or 'no finding'})"
        )
    for note in res.notes:
        con.print(f"  note: {note}")
    con.print(f"  units   {js}\n  image   {png}")
    return 0


def _cmd_watch(args: argparse.Namespace) -> int:
    def update(u: pipeline.WatchUpdate) -> None:
        print(json.dumps(u.to_dict()), flush=True)

    def note(line: str) -> None:
        print(f"scaffscan: {line}", file=sys.stderr, flush=True)

    pipeline.watch(
        args.source,
        args.out,
        on_update=update,
        on_note=note,
        min_interval=args.interval,
        timeout=args.timeout,
        topic=args.topic,
        bag_messages=args.bag_messages,
    )
    return 0


def _cmd_patrol(args: argparse.Namespace) -> int:
    from scaffscan.bev import read_trajectory, record_waypoints, replay_route

    if args.action == "record":
        t, xyz = read_trajectory(args.trajectory)
        wps = record_waypoints(t, xyz, every=args.every)
        text = "x,y,z\n" + "".join(f"{x:.4f},{y:.4f},{z:.4f}\n" for x, y, z in wps)
        if args.out:
            from scaffscan.bev import write_atomic

            write_atomic(args.out, text.encode())
            print(f"{len(wps)} waypoints written to {args.out}")
        else:
            sys.stdout.write(text)
        return 0
    from scaffscan.bev import read_route

    wps = read_route(args.route)
    t, xyz = read_trajectory(args.trajectory)
    last = -1
    for (i, goal), ti in zip(replay_route(wps, xyz, radius=args.radius), t, strict=True):
        if i != last:
            g = None if goal is None else [round(float(v), 3) for v in goal]
            print(json.dumps({"t": round(float(ti), 3), "goal_index": i, "goal": g}), flush=True)
            last = i
    done = last >= len(wps)
    print(
        f"{min(last, len(wps))} of {len(wps)} waypoints reached"
        + ("" if done else " (route not finished)"),
        file=sys.stderr,
    )
    return 0


def _cmd_segment(args: argparse.Namespace) -> int:
    res = pipeline.segment_file(args.scan, args.out, model=args.model, weights=args.weights)
    if args.json:
        print(json.dumps({"path": str(res.path), "n_points": res.n_points, "counts": res.counts,
                          "seconds": round(res.seconds, 3)}))  # fmt: skip
        return 0
    con = _out()
    counts = ", ".join(f"{n:,} {name}" for name, n in res.counts.items())
    con.print(f"[bold]{args.scan}[/bold]: {res.n_points:,} points segmented in "
              f"{res.seconds:.1f} s ({args.model}): {counts}")  # fmt: skip
    con.print(f"  wrote {res.path}")
    return 0


def _cmd_train_segmenter(args: argparse.Namespace) -> int:
    with _progress("simulating labelled scans and training the segmenter") as tick:
        seg, path = pipeline.write_trained(
            args.out, seed=args.seed, n_scenes=args.scenes, progress=tick
        )
    _out().print(
        f"trained the classical segmenter on {args.scenes} simulated scans (seeds {args.seed}.."
        f"{args.seed + args.scenes - 1}, {seg.n_train_voxels_:,} voxels); wrote {path}"
    )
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
    _add_export(sub)
    _add_rules(sub)
    _add_design(sub)
    _add_evaluate(sub)
    _add_diff(sub)
    _add_register(sub)
    _add_bev(sub)
    _add_watch(sub)
    _add_patrol(sub)
    _add_segment(sub)
    _add_train_segmenter(sub)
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
    p.add_argument(
        "--scan-plan",
        choices=SCAN_PLANS,
        default=None,
        help="where the terrestrial stations stand: in front, at the ends, on every working "
        "lift (blind in a 30° cone below; default: in front and one on the top lift)",
    )
    p.add_argument(
        "--plan",
        choices=("straight", "L", "U"),
        default="straight",
        help="the scaffold's plan: one straight run, an L round the building's external "
        "corner (--bays along the front, --side-bays along the side, no stair bay) or a U "
        "round both its corners (--side-bays along each side); stations follow the building "
        "round; default: straight",
    )
    p.add_argument(
        "--side-bays",
        type=int,
        default=2,
        help="bays of an L or U plan's side runs (default: 2)",
    )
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
        help="where the terrestrial scanner stood, a text file of x y z per line (scan frame "
        "and units): a deck or toe-board in a station's blind spot is found whole, the spot "
        "recorded as unseen; with --design, a place no station could see is not_observed, "
        "never missing",
    )
    p.add_argument(
        "--formats",
        default="html",
        metavar="LIST",
        help="files to write beside report.json, a comma list of html, ifc, fcstd, glb, dxf, "
        "las (labelled.laz), bcf, or all (default: html); see docs/outputs.md",
    )
    p.add_argument("--quiet", action="store_true", help="no progress on the terminal")
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--level",
        default="auto",
        metavar="{auto,input,structure}",
        help="which vertical to level on: the scan's own z (input: scanners and SLAM carry "
        "gravity), the scaffold's uprights and decks (structure), or auto: the input's unless "
        "the structure and the ground agree with each other and not with it (default: auto; "
        "the report's frame.level says which was used and why)",
    )
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.set_defaults(func=_cmd_inspect)


def _add_export(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``export`` subcommand and its arguments."""
    p = sub.add_parser(
        "export",
        help="convert a report.json to html, ifc, fcstd, glb, dxf, bcf or a labelled las/laz/ply",
        description="Write REPORT (a report.json of scaffscan inspect) as one file: "
        "report.html, IFC4, FreeCAD FCStd, GLB, 3D DXF, BCF 3.0 or a labelled cloud "
        "(.las/.laz/.ply, which needs the scan: --cloud, or the report's input file where it is "
        "found). See docs/outputs.md.",
    )
    p.add_argument("report", help="the report.json")
    p.add_argument(
        "--to", required=True, metavar="FORMAT", help="html, ifc, fcstd, glb, dxf, bcf or las"
    )
    p.add_argument("--out", required=True, help="the file to write")
    p.add_argument("--cloud", help="the scan the report came from (las; drawn by html and glb)")
    p.add_argument(
        "--units",
        choices=tuple(pipeline.UNITS),
        default="m",
        help="length unit of --cloud, as given to inspect (default: m)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seed", type=int, default=0, help="random seed (default: 0)")
    p.set_defaults(func=_cmd_export)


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
        help="read a design (drawings, DXF, PDF, IFC) into design.json",
        description="Read the approved design: one drawing sheet (front, side and plan views) "
        "or up to three view images (in the order front, side, plan where they have no "
        "captions), a DXF (2D views or a 3D model), a PDF (vector or scanned) or an IFC, into "
        "a 3D design "
        "model written as design.json (schema scaffscan.report/1, source design; the design "
        "frame: metres, origin at the scaffold's minimum corner, x along the facade, z up).",
    )
    p.add_argument(
        "drawings",
        nargs="+",
        help="SHEET.png, or FRONT.png SIDE.png PLAN.png, or DESIGN.dxf, .pdf or .ifc",
    )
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


def _add_diff(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``diff`` subcommand and its arguments."""
    p = sub.add_parser(
        "diff",
        help="what changed between two inspections (two report.json files)",
        description="Align the old inspection's as-built model onto the new one (the upright "
        "search of design alignment) and list every component added, removed, moved or changed, "
        "and every finding new, gone or still open, per bay, located in the new scan's frame. A "
        "component absent from the new model whose place the new scan did not show is "
        "not_observed, not removed.",
    )
    p.add_argument("old", metavar="OLD_REPORT", help="the earlier report.json")
    p.add_argument("new", metavar="NEW_REPORT", help="the later report.json")
    p.add_argument("--out", help="changes.json to write")
    p.add_argument("--json", action="store_true", help="print the changes as JSON")
    p.set_defaults(func=_cmd_diff)


def _add_register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``register`` subcommand and its arguments."""
    p = sub.add_parser(
        "register",
        help="register station scans (one per scanner position) into one cloud",
        description="Register terrestrial station scans, each in its scanner's own frame (the "
        "scanner levelled, its heading and position unknown), with no initial guess: each "
        "pair's coarse pose from the scaffold's vertical structure in plan, checked against "
        "what each scanner saw through, refined by point-to-plane ICP, then every station "
        "refined together over all overlapping pairs. Writes the merged cloud (every point "
        "once, station by station in the order given, with `station` per point, 0 for the "
        "first file) in the first station's frame. A station that overlaps no other is refused "
        "(exit 2, the reason) and nothing is written.",
    )
    p.add_argument("scans", metavar="SCAN", nargs="+", help="station scans, two or more")
    p.add_argument("--out", required=True, help="the merged cloud to write (LAS/LAZ, PLY, ...)")
    p.add_argument("--poses", help="poses.json to write: each station's pose and each pair's fit")
    p.add_argument(
        "--e57", help="the survey as one E57 file: each scan in its frame, with its pose"
    )
    p.add_argument("--json", action="store_true", help="print the poses as JSON")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_register)


def _add_bev(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``bev`` subcommand and its arguments."""
    p = sub.add_parser(
        "bev",
        help="bird's-eye view of a scan: units safe / unsafe / not observed, and an image",
        description="Render the scan's bird's-eye view and judge each scaffold unit (a bay in "
        "plan, all its lifts): unsafe where a lift lacks both a deck and a stair, not_observed "
        "where the map does not show enough, safe otherwise. Units are the as-built bays of "
        "the geometric inspection (whose verdict each unit also carries), or found on the "
        "image where it finds none. Writes OUT/units.json and OUT/bev.png.",
    )
    p.add_argument("scan", help="the scan or map (LAS/LAZ, PLY, PCD, E57, XYZ)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--units", choices=("mm", "cm", "m", "in", "ft"), default="m")
    p.add_argument("--rules", default="en", help="the inspection's rule pack (default: en)")
    p.add_argument(
        "--no-inspect",
        action="store_true",
        help="skip the geometric inspection: find units on the image (the map's z must be up)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true", help="print units.json instead of a summary")
    p.set_defaults(func=_cmd_bev)


def _add_watch(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``watch`` subcommand and its arguments."""
    p = sub.add_parser(
        "watch",
        help="follow a growing map; print the units once a second as JSON lines",
        description="Follow a folder that map snapshots (PCD, PLY, LAS) are written into "
        "(names starting with a dot are still being written), or a ROS 1 / ROS 2 bag of "
        "sensor_msgs/PointCloud2; at most once per interval print one JSON line "
        '{"t", "n_points", "units": [...]} and rewrite OUT/bev.png and OUT/units.json. '
        "Only new points are processed. The map's z must be up.",
    )
    p.add_argument("source", help="snapshot folder, or a .bag / .db3 / .mcap bag")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--interval", type=float, default=1.0, help="seconds between updates (1)")
    p.add_argument(
        "--timeout",
        type=float,
        help="folder: stop after this many seconds without a new snapshot (exit 2 if none came)",
    )
    p.add_argument("--topic", help="the bag's PointCloud2 topic (default: all)")
    p.add_argument(
        "--bag-messages",
        choices=("scans", "maps"),
        default="scans",
        help="a bag's messages are new points (scans) or the whole map so far (maps)",
    )
    p.set_defaults(func=_cmd_watch)


def _add_patrol(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``patrol`` subcommand (``record`` and ``replay``) and its arguments."""
    p = sub.add_parser(
        "patrol",
        help="waypoints from a trajectory (record) and a route replay (replay)",
        description="record: keep a waypoint every N seconds of a trajectory (TUM or CSV "
        "poses). replay: follow a trajectory against a route and print each new goal as a "
        "JSON line; a goal is reached within the radius in plan.",
    )
    acts = p.add_subparsers(dest="action", required=True, metavar="ACTION")
    r = acts.add_parser("record", help="waypoints from a trajectory")
    r.add_argument("trajectory", help="TUM (t x y z qx qy qz qw) or CSV (t,x,y,z) poses")
    r.add_argument("--every", type=float, default=4.0, help="seconds between waypoints (4)")
    r.add_argument("--out", help="route CSV to write (default: stdout)")
    r.set_defaults(func=_cmd_patrol)
    q = acts.add_parser("replay", help="the goals a trajectory reaches along a route")
    q.add_argument("route", help="route CSV (x,y,z) from patrol record")
    q.add_argument("trajectory", help="the robot's poses (TUM or CSV)")
    q.add_argument("--radius", type=float, default=0.6, help="arrival radius, metres (0.6)")
    q.set_defaults(func=_cmd_patrol)


def _add_segment(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``segment`` subcommand and its arguments."""
    p = sub.add_parser(
        "segment",
        help="label every point: background, vertical, horizontal, platform, stair, raker, bracing",
        description="Segment a scan with the shipped classical segmenter and write every input "
        "point, in order, with its class in an extra dimension 'semantic' (uint8: 0 background, "
        "1 vertical, 2 horizontal, 3 platform incl. toe-boards, 4 stair, 5 raker, 6 bracing) "
        "and in the LAS classification field (1 background, 65..70 the classes 1..6).",
    )
    p.add_argument("scan", help="the point-cloud file (metres, z up)")
    p.add_argument("--out", required=True, help="labelled cloud to write (.las, .laz or .ply)")
    p.add_argument(
        "--model",
        choices=pipeline.SEGMENT_MODELS,
        default="classical",
        help="the segmenter (default: %(default)s)",
    )
    p.add_argument("--weights", help="a segmenter file from train-segmenter (default: shipped)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_cmd_segment)


def _add_train_segmenter(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``train-segmenter`` subcommand and its arguments."""
    p = sub.add_parser(
        "train-segmenter",
        help="train the classical segmenter on simulated scans (reproduces the shipped one)",
        description="Simulate labelled scans (TLS and SLAM, defects, sheeting, clutter, "
        "people) from seeds SEED.., train the classical segmenter on them and write it. "
        "--seed 0 with the default --scenes gives the shipped segmenter, byte for byte with "
        "the same scikit-learn.",
    )
    p.add_argument("--seed", type=int, default=0, help="first scene seed (default: 0)")
    p.add_argument(
        "--scenes",
        type=int,
        default=pipeline.TRAIN_SCENES,
        help="simulated scans to train on (default: %(default)s)",
    )
    p.add_argument("--out", required=True, help="segmenter file to write")
    p.set_defaults(func=_cmd_train_segmenter)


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
