"""The ``scaffscan`` argument parser: one function adds each subcommand, in the help's order."""

from __future__ import annotations

import argparse

import scaffscan.pipeline as pipeline
from scaffscan._version import __version__
from scaffscan.cli._commands import (
    _cmd_bev,
    _cmd_demo,
    _cmd_design,
    _cmd_diff,
    _cmd_evaluate,
    _cmd_export,
    _cmd_info,
    _cmd_inspect,
    _cmd_patrol,
    _cmd_register,
    _cmd_rules,
    _cmd_segment,
    _cmd_synth,
    _cmd_train_bev,
    _cmd_train_segmenter,
    _cmd_watch,
)
from scaffscan.synth import SCAN_PLANS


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
    _add_train_bev(sub)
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
        choices=("straight", "L", "U", "O", "T", "A"),
        default="straight",
        help="the scaffold's plan: one straight run, an L round the building's external "
        "corner (--bays along the front, --side-bays along the side, no stair bay), a U "
        "round both its corners (--side-bays along each side), O, closed round all four "
        "faces (a back run of --bays too), stations following the building round, or T, a run "
        "of --bays and a free-standing one-bay tower beside it (a station on its deck too), "
        "or A, two runs at --side-angle to each other round an obtuse corner; default: "
        "straight",
    )
    p.add_argument(
        "--side-bays",
        type=int,
        default=2,
        help="bays of an L, U, O or A plan's side runs (default: 2)",
    )
    p.add_argument(
        "--side-angle",
        type=float,
        default=45.0,
        help="an A plan's angle between its runs, 30 to 60 degrees (default: 45)",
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
    p.add_argument(
        "scan",
        nargs="+",
        metavar="SCAN",
        help="the point-cloud file; several: station scans not yet registered, each in its "
        "scanner's frame (registered first, as scaffscan register does)",
    )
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
        "never missing. Without it, the stations an E57 file's scan poses or a LAS file's "
        "point_source_id and NAME.poses.json carry are used",
    )
    p.add_argument(
        "--trajectory",
        metavar="FILE",
        help="a SLAM map's trajectory, TUM (t x y z qx qy qz qw) or CSV (t,x,y,z), scan frame "
        "and units: its positions stand for the scanner's, as --stations does",
    )
    p.add_argument(
        "--previous",
        metavar="OLD_REPORT",
        help="an earlier report.json of this scaffold: what changed since goes into report.json "
        "as changes (see scaffscan diff)",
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
    _add_tiling(p)
    p.set_defaults(func=_cmd_inspect)


def _add_tiling(p: argparse.ArgumentParser) -> None:
    """The ``inspect`` options of a tiled inspection (large sites, Dask)."""
    t = p.add_argument_group(
        "large sites", "a tiled inspection: memory bounded by a tile (see docs/large_sites.md)"
    )
    t.add_argument(
        "--tile",
        type=float,
        metavar="M",
        help="cut each scaffold of the site into tiles M metres long along it, read the scan in "
        "chunks and inspect each tile on its own (components crossing a border kept once)",
    )
    t.add_argument(
        "--overlap",
        type=float,
        metavar="M",
        help="how far each tile reaches past its ends, metres, at least a bay (default: 4)",
    )
    t.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="inspect the tiles on a local Dask cluster of N worker processes",
    )
    t.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="inspect the tiles on a running Dask scheduler, e.g. tcp://HOST:8786 (its workers "
        "read --spill)",
    )
    t.add_argument(
        "--spill",
        metavar="DIR",
        help="folder for the tiles' points (default: a temporary folder; with --scheduler, one "
        "the workers read at the same path)",
    )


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
        "and every finding new, gone or still open, per bay, located in the new scan's frame. "
        "Where the scans the reports name can be read (input.path, then beside the report; the "
        "stations file beside each), a component one model lacks is looked for in the other "
        "scan's points first: shown there, it is no change; removed or added only where that "
        "scan saw its place empty; not_observed where it could not show it.",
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
        "image where it finds none. A small CNN then classifies each unit's lifts from their "
        "bird's-eye crops; it can make a unit less safe, never safer, and where its verdict "
        "and the geometric one differ the unit is listed. Writes OUT/units.json and OUT/bev.png.",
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
    p.add_argument(
        "--no-classifier",
        action="store_true",
        help="skip the learned stage (the CNN on each unit's crop): geometric verdicts only",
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


def _add_train_bev(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """The ``train-bev`` subcommand and its arguments."""
    p = sub.add_parser(
        "train-bev",
        help="train the bird's-eye unit classifier on simulated units (reproduces the shipped one)",
        description="Simulate sites (towers to 6-bay runs, missing platforms and stairs, other "
        "defects, sheeting, clutter, people, surface samples, SLAM and TLS maps, partial maps) "
        "from SEED, train the small CNN that classifies each lift of a unit from its "
        "bird's-eye crop, and write it as ONNX. Needs the train extra (torch). --seed 0 with "
        "the defaults gives the shipped network.",
    )
    p.add_argument("--seed", type=int, default=0, help="every random draw (default: 0)")
    p.add_argument("--sites", type=int, default=60, help="simulated sites (default: 60)")
    p.add_argument("--epochs", type=int, default=30, help="passes over the crops (default: 30)")
    p.add_argument("--steps", type=int, help="stop after this many optimiser steps")
    p.add_argument(
        "--surface-only",
        action="store_true",
        help="map the sites by surface sampling only (no ray-cast scanner: faster)",
    )
    p.add_argument("--out", required=True, help="the ONNX file to write")
    p.set_defaults(func=_cmd_train_bev)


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
