"""The subcommands: each reads its arguments, calls :mod:`scaffscan.pipeline`, prints the result."""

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
from scaffscan.errors import InvalidInputError
from scaffscan.model import Report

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
            side_angle_deg=args.side_angle,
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
        "stations": report.model.metadata.get("stations"),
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
            trajectory=args.trajectory,
            level=args.level,
            rng=args.seed,
            progress=tick,
            formats=formats,
            on_written=_written(quiet),
            previous=args.previous,
            tile=args.tile,
            overlap=args.overlap,
            workers=args.workers,
            scheduler=args.scheduler,
            spill=args.spill,
        )
    outputs = {f: str(path.parent / pipeline.FILE_NAMES[f]) for f in formats}
    if args.json:
        print(json.dumps(_summary(report, path, outputs, time.perf_counter() - t0)))
        return 0
    con = _out()
    model = report.model
    name = args.scan[0] if len(args.scan) == 1 else report.input.path if report.input else ""
    con.print(f"[bold]{name}[/bold]: {len(model)} components, {len(model.bays)} bays")
    if model.metadata.get("stations"):
        con.print(f"  {pipeline.stations_line(model.metadata['stations'])}")
    if model.metadata.get("scaffolds"):
        parts = [
            f"{s['id']} ({len(s['bays'])} bays, {len(s['tiles'])} tiles)"
            for s in model.metadata["scaffolds"]
        ]
        con.print(f"  {len(parts)} scaffold(s), inspected in tiles: {', '.join(parts)}")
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
    if "changes" in report.extra:
        ch = report.extra["changes"]
        counts = ", ".join(f"{n} {name}" for name, n in ch["counts"].items())
        con.print(f"changes since {ch['previous']}: {counts}", soft_wrap=True)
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
    gaps = report.extra["status"].get("judged", {}).get("bay_gaps", 0)
    if gaps:
        con.print(
            f"  [yellow]{gaps} gap(s) between bays[/yellow] that no bay holds: nothing there "
            "was judged (see the notes)"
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
    for note in ch.evidence.get("notes", []):
        _err.print(f"scaffscan: note: {note}", soft_wrap=True)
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
            classify=not args.no_classifier,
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
    for d in res.classifier_disagreements:
        con.print(
            f"  [yellow]disagreement[/yellow] {d['unit']}: geometry {d['geometric']}, "
            f"classifier {d['classifier']} (p {d['classifier_score']:.2f}), unit {d['status']}"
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


def _cmd_train_bev(args: argparse.Namespace) -> int:
    lines: list[str] = []
    with _progress("simulating units and training the bird's-eye classifier") as tick:

        def say(line: str) -> None:
            lines.append(line)
            tick(min(0.95, len(lines) / (args.sites + args.epochs + 2)))

        res = pipeline.train_bev(
            args.out,
            seed=args.seed,
            n_sites=args.sites,
            epochs=args.epochs,
            max_steps=args.steps,
            scanned=not args.surface_only,
            progress=say,
        )
    con = _out()
    for line in lines[-3:]:
        con.print(f"  {line}")
    acc = "-" if res.validate_accuracy is None else f"{res.validate_accuracy:.3f}"
    con.print(
        f"trained the unit classifier on {res.n_train:,} lifts of {res.n_sites} simulated sites "
        f"(seed {res.seed}, {res.steps} steps, held-back accuracy {acc}); wrote {res.out} "
        f"({res.model_bytes:,} bytes)"
    )
    return 0


# ---------------------------------------------------------------------------------- parser
