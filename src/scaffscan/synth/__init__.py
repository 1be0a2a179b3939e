"""Simulated scaffolds, sites and scans with known truth: how scaffscan tests itself."""

from scaffscan.synth._alter import AlteredScaffold, alter_scaffold, jitter_model
from scaffscan.synth._cad import write_design_dxf, write_design_ifc
from scaffscan.synth._defects import DEFECTS, inject_defect
from scaffscan.synth._drawing import FONTS, Sheet, Style, ViewMap, render_sheet, write_sheet
from scaffscan.synth._ground import ground_height, lean_scaffold, set_on_ground
from scaffscan.synth._pdf import write_design_pdf, write_scanned_pdf
from scaffscan.synth._place import place, placement
from scaffscan.synth._plan import (
    angled_plan_scaffold,
    angled_plan_stations,
    l_plan_scaffold,
    l_plan_stations,
    o_plan_scaffold,
    tower_plan_scaffold,
    tower_plan_stations,
    u_plan_scaffold,
)
from scaffscan.synth._scaffold import (
    STANDARD_BAY_SIZES,
    generate_scaffold,
    stair_stringers,
    stair_treads,
)
from scaffscan.synth._scanner import RayCaster
from scaffscan.synth._scene import build_site, mesh_scaffold
from scaffscan.synth._site import SceneMesh, Sheeting, Site, draw_sheeting
from scaffscan.synth._slam import default_path, scan_slam
from scaffscan.synth._survey import StationSurvey, scan_survey, survey_stations
from scaffscan.synth._tls import SCAN_PLANS, default_stations, scan_tls

__all__ = [
    "DEFECTS",
    "FONTS",
    "SCAN_PLANS",
    "STANDARD_BAY_SIZES",
    "AlteredScaffold",
    "RayCaster",
    "SceneMesh",
    "Sheet",
    "Sheeting",
    "Site",
    "StationSurvey",
    "Style",
    "ViewMap",
    "alter_scaffold",
    "angled_plan_scaffold",
    "angled_plan_stations",
    "build_site",
    "default_path",
    "default_stations",
    "draw_sheeting",
    "generate_scaffold",
    "ground_height",
    "inject_defect",
    "jitter_model",
    "l_plan_scaffold",
    "l_plan_stations",
    "lean_scaffold",
    "mesh_scaffold",
    "o_plan_scaffold",
    "place",
    "placement",
    "render_sheet",
    "scan_slam",
    "scan_survey",
    "scan_tls",
    "set_on_ground",
    "stair_stringers",
    "stair_treads",
    "survey_stations",
    "tower_plan_scaffold",
    "tower_plan_stations",
    "u_plan_scaffold",
    "write_design_dxf",
    "write_design_ifc",
    "write_design_pdf",
    "write_scanned_pdf",
    "write_sheet",
]
