"""A parametric system scaffold (Ringlock/Cuplock style) with known truth.

The local frame: the façade runs along +x, the building wall is the plane y = 0, the inner
uprights stand at ``y = wall_gap`` and the outer ones at ``y = wall_gap + bay_width``, the ground
is z = 0. Metres throughout.

Levels. Lift ``i`` (1 = lowest working level) has its deck, the walking surface, at
``z = i * lift_height``; its ledgers and transoms have their axes one tube radius lower, so the
platform's top face is flush with the transoms' tops. Lift 0, when ``base_ledger_height`` is set,
is the ledger frame near the ground (no deck).

Ids. Sequential per kind, in generation order: ``U`` uprights, ``BP`` base plates, ``L`` ledgers,
``T`` transoms, ``G`` guardrails, ``BR`` braces, ``R`` rakers, ``P`` platforms, ``TB`` toe-boards,
``S`` stair flights; bays ``B1``, ``B2``, ... along +x (the stair bay included). Members shared by
two bays (uprights, base plates, transoms, rakers) have ``bay=None`` and ``attrs["column"]``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np

from scaffscan._validate import check_positive, check_range
from scaffscan.errors import InvalidInputError
from scaffscan.model import (
    TUBE_DIAMETER,
    Bay,
    Board,
    Component,
    ComponentKind,
    Lift,
    ModelSource,
    ScaffoldModel,
    Stair,
    Tube,
)
from scaffscan.model._stair_parts import (
    STRINGER_SECTION,
    TREAD_THICKNESS,
    stair_stringers,
    stair_treads,
)
from scaffscan.typing import FloatArray, RngLike

__all__ = [
    "STANDARD_BAY_SIZES",
    "STRINGER_SECTION",
    "TREAD_THICKNESS",
    "generate_scaffold",
    "stair_stringers",
    "stair_treads",
]

STANDARD_BAY_SIZES: tuple[float, ...] = (0.73, 1.09, 1.40, 1.57, 2.07, 2.57, 3.07)
"""System ledger and transom lengths (node to node), metres."""

BASE_HEIGHT = 0.15
"""Height of an upright's foot (the base jack's collar) above the ground, metres."""
BASE_PLATE_SIZE = 0.15
BASE_PLATE_THICKNESS = 0.006
UPRIGHT_STUB = 0.05
"""How far the uprights reach above the top guardrail, metres."""
TOE_BOARD_THICKNESS = 0.03
_STAIR_CLEARANCE = 0.05
_R = TUBE_DIAMETER / 2
_SIZE_TOL = 1e-3


def generate_scaffold(
    *,
    n_bays: int = 5,
    n_lifts: int = 2,
    bay_length: float | Sequence[float] = 2.07,
    bay_width: float = 0.73,
    lift_height: float = 2.0,
    wall_gap: float = 0.3,
    stair: bool = True,
    stair_position: Literal["start", "end"] = "end",
    stair_bay_length: float = 2.57,
    rise: float = 0.2,
    going: float | None = None,
    braces: Sequence[int] | None = None,
    rakers: Sequence[int] | None = None,
    raker_reach: float = 1.2,
    plank_width: float = 0.32,
    plank_gap: float = 0.01,
    plank_thickness: float = 0.05,
    base_ledger_height: float | None = 0.5,
    top_rail: float = 1.0,
    mid_rail: float = 0.5,
    toe_board_height: float = 0.15,
    standard_sizes: bool = True,
    jitter: float = 0.0,
    rng: RngLike = None,
) -> ScaffoldModel:
    """A system scaffold along a façade, as a truth :class:`~scaffscan.model.ScaffoldModel`.

    Parameters
    ----------
    n_bays : int
        Working bays (with platforms), 1 to 50; the stair bay comes on top.
    n_lifts : int
        Working lifts, 1 to 20; every lift of every working bay gets a platform.
    bay_length : float or sequence of float
        Bay length along the façade (node to node), metres; one value or one per working bay.
    bay_width : float
        Inner to outer upright, metres.
    lift_height : float
        Height between decks (and from the ground to the first deck), metres, 1.2 to 5.
    wall_gap : float
        Wall (y = 0) to the inner uprights, metres.
    stair : bool
        Add a stair bay with one flight per lift.
    stair_position : {"start", "end"}
        The stair bay before the first working bay (x = 0) or after the last.
    stair_bay_length : float
        Length of the stair bay, metres.
    rise : float
        Wanted rise per step, metres; the flight gets ``round(lift_height / rise)`` risers of
        equal height.
    going : float, optional
        Horizontal tread spacing, metres; default 0.25 m, shortened where the flight would not
        fit in the stair bay.
    braces : sequence of int, optional
        Numbers (1-based, along +x, stair bay included) of the bays whose outer face gets a
        diagonal brace in every lift; default every third bay from the first.
    rakers : sequence of int, optional
        Columns (1-based upright lines along +x) that get a raker from the outer upright's first
        lift node down to the ground ``raker_reach`` metres outside; default the two end columns.
    plank_width, plank_gap, plank_thickness : float
        The planks a platform is made of (steel decks 0.32 m; timber boards 0.225 m), metres.
    base_ledger_height : float or None
        Axis height of the ledger frame near the ground (lift 0); ``None`` for none.
    top_rail, mid_rail, toe_board_height : float
        Guardrail axis heights and toe-board height above each deck, metres.
    standard_sizes : bool
        Require bay lengths and width to be in :data:`STANDARD_BAY_SIZES`.
    jitter : float
        Standard deviation of a random plan offset of every upright line (construction
        tolerance), metres; 0 builds the nominal grid exactly.
    rng : seed or Generator
        Used only when ``jitter > 0``.

    Returns
    -------
    ScaffoldModel
        Source ``truth``; ``metadata["spec"]`` holds the keyword arguments (JSON types, the
        defaults resolved), so ``generate_scaffold(**model.metadata["spec"])`` rebuilds it.

    Notes
    -----
    A stair flight of lift ``i`` climbs from deck ``i - 1`` (the ground for lift 1) to deck
    ``i``: ``n_steps`` is the number of treads, ``rise = lift_height / (n_steps + 1)`` the height
    between consecutive treads (and from the foot to the first, and from the last to the deck
    above), ``going`` the horizontal spacing of the treads, so the flight's footprint is
    ``(n_steps + 1) * going`` long. Flights alternate direction lift by lift.
    Component attrs: ``side`` ("inner", "outer", "end") and ``column`` for uprights, ledgers,
    transoms, guardrails and toe-boards; ``rail`` ("top", "mid") for guardrails; ``planks``,
    ``plank_width`` for platforms; ``jack_height`` and ``upright`` for base plates;
    ``tread_size`` [width, depth, thickness], ``stringer_section`` [width, depth], ``climb``,
    ``flight`` for stairs (see :func:`stair_treads`, :func:`stair_stringers`).

    Examples
    --------
    >>> m = generate_scaffold(n_bays=2, n_lifts=1, stair=False)
    >>> m.counts()["upright"], m.counts()["platform"], [b.id for b in m.bays]
    (6, 2, ['B1', 'B2'])
    """
    given = dict(locals())  # the keyword arguments exactly as passed, before any is resolved
    spec = _resolve_spec(given)
    return _Builder(spec, np.random.default_rng(rng)).build()


def _resolve_spec(given: Mapping[str, Any]) -> dict[str, Any]:
    """Check :func:`generate_scaffold`'s arguments in turn and resolve its defaults.

    The first bad argument raises ``InvalidInputError``. The result is the model's
    ``metadata["spec"]`` (JSON types): every argument but ``rng``, checked and resolved.
    """
    n_bays = _check_int(given["n_bays"], name="n_bays", low=1, high=50)
    n_lifts = _check_int(given["n_lifts"], name="n_lifts", low=1, high=20)
    lengths = _bay_lengths(given["bay_length"], n_bays)
    bay_width = check_positive(given["bay_width"], name="bay_width")
    stair = given["stair"]
    stair_bay_length = check_positive(given["stair_bay_length"], name="stair_bay_length")
    if given["standard_sizes"]:
        _check_standard_sizes(lengths, bay_width, [stair_bay_length] if stair else [])
    lift_height = check_range(given["lift_height"], name="lift_height", low=1.2, high=5.0)
    wall_gap = check_positive(given["wall_gap"], name="wall_gap", allow_zero=True)
    stair_position = given["stair_position"]
    if stair_position not in ("start", "end"):
        raise InvalidInputError(f"stair_position must be 'start' or 'end'; got {stair_position!r}")
    rise = check_range(given["rise"], name="rise", low=0.1, high=0.3)
    n_bays_all = n_bays + (1 if stair else 0)
    going = _stair_going(
        given["going"],
        stair=stair,
        n_risers=max(2, round(lift_height / rise)),
        stair_bay_length=stair_bay_length,
    )
    brace_bays, raker_cols = _brace_bays_and_raker_columns(
        given["braces"], given["rakers"], n_bays_all=n_bays_all
    )
    base_ledger_height, mid_rail, top_rail = _rail_heights(
        given["base_ledger_height"], given["mid_rail"], given["top_rail"], lift_height=lift_height
    )
    spec: dict[str, Any] = {
        "n_bays": n_bays,
        "n_lifts": n_lifts,
        "bay_length": lengths,
        "bay_width": bay_width,
        "lift_height": lift_height,
        "wall_gap": wall_gap,
        "stair": bool(stair),
        "stair_position": str(stair_position),
        "stair_bay_length": stair_bay_length,
        "rise": rise,
        "going": float(going),
        "braces": brace_bays,
        "rakers": raker_cols,
        "raker_reach": check_positive(given["raker_reach"], name="raker_reach"),
        "plank_width": check_positive(given["plank_width"], name="plank_width"),
        "plank_gap": check_positive(given["plank_gap"], name="plank_gap", allow_zero=True),
        "plank_thickness": check_positive(given["plank_thickness"], name="plank_thickness"),
        "base_ledger_height": base_ledger_height,
        "top_rail": top_rail,
        "mid_rail": mid_rail,
        "toe_board_height": check_range(
            given["toe_board_height"], name="toe_board_height", low=0.01, high=1.0
        ),
        "standard_sizes": bool(given["standard_sizes"]),
        "jitter": check_positive(given["jitter"], name="jitter", allow_zero=True),
    }
    if spec["plank_width"] > bay_width - TUBE_DIAMETER:
        raise InvalidInputError(
            f"plank_width {given['plank_width']} m does not fit between uprights "
            f"{bay_width} m apart"
        )
    return spec


def _bay_lengths(bay_length: float | Sequence[float], n_bays: int) -> list[float]:
    """One checked length per working bay, metres, from one value or a sequence."""
    if isinstance(bay_length, int | float | np.floating | np.integer):
        lengths = [float(bay_length)] * n_bays
    else:
        lengths = [float(v) for v in np.asarray(bay_length, dtype=np.float64).ravel()]
        if len(lengths) != n_bays:
            raise InvalidInputError(
                f"bay_length needs one value per working bay ({n_bays}); got {len(lengths)}"
            )
    return [check_positive(v, name="bay_length") for v in lengths]


def _check_standard_sizes(
    lengths: Sequence[float], bay_width: float, stair_lengths: Sequence[float]
) -> None:
    """Raise where a bay length, the width or the stair bay's length is no system size."""
    for name, values in (
        ("bay_length", lengths),
        ("bay_width", [bay_width]),
        ("stair_bay_length", stair_lengths),
    ):
        for v in values:
            if min(abs(v - s) for s in STANDARD_BAY_SIZES) > _SIZE_TOL:
                sizes = ", ".join(f"{s:.2f}" for s in STANDARD_BAY_SIZES)
                raise InvalidInputError(
                    f"{name} {v} m is not a standard ledger size ({sizes}); "
                    "pass standard_sizes=False for a special length"
                )


def _stair_going(
    going: float | None, *, stair: bool, n_risers: int, stair_bay_length: float
) -> float:
    """The flights' tread spacing, metres: 0.25 m or shorter to fit, else the checked one."""
    room = stair_bay_length - TUBE_DIAMETER - 2 * 0.01
    if going is None:
        return min(0.25, room / n_risers)
    going_v = check_range(going, name="going", low=0.1, high=0.5)
    if stair and going_v * n_risers > room + 1e-9:
        raise InvalidInputError(
            f"a flight of {n_risers} risers with going {going_v} m is "
            f"{going_v * n_risers:.2f} m long; the stair bay has {room:.2f} m between its "
            "uprights; lengthen stair_bay_length or shorten going"
        )
    return going_v


def _brace_bays_and_raker_columns(
    braces: Sequence[int] | None, rakers: Sequence[int] | None, *, n_bays_all: int
) -> tuple[list[int], list[int]]:
    """The braced bays (default every third from the first) and the raker columns (default
    both ends), 1-based, checked and without repeats."""
    brace_bays = (
        list(range(1, n_bays_all + 1, 3))
        if braces is None
        else [_check_int(b, name="braces", low=1, high=n_bays_all) for b in braces]
    )
    raker_cols = (
        [1, n_bays_all + 1]
        if rakers is None
        else [_check_int(c, name="rakers", low=1, high=n_bays_all + 1) for c in rakers]
    )
    if len(set(brace_bays)) != len(brace_bays) or len(set(raker_cols)) != len(raker_cols):
        raise InvalidInputError("braces and rakers must not repeat a bay or column")
    return brace_bays, raker_cols


def _rail_heights(
    base_ledger_height: float | None, mid_rail: float, top_rail: float, *, lift_height: float
) -> tuple[float | None, float, float]:
    """The checked base ledger, mid-rail and top-rail heights, metres, each within the lift."""
    if base_ledger_height is not None:
        base_ledger_height = check_range(
            base_ledger_height, name="base_ledger_height", low=0.2, high=lift_height - 0.3
        )
    mid_rail = check_range(mid_rail, name="mid_rail", low=0.1, high=lift_height - 0.1)
    top_rail = check_range(top_rail, name="top_rail", low=mid_rail + 0.05, high=lift_height - 0.05)
    return base_ledger_height, mid_rail, top_rail


def _check_int(value: Any, *, name: str, low: int, high: int) -> int:
    try:
        ok = not isinstance(value, bool) and int(value) == value
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise InvalidInputError(f"{name} must be an integer; got {value!r}")
    return int(check_range(int(value), name=name, low=low, high=high))


class _Builder:
    """Turns a resolved spec into components and bays."""

    def __init__(self, spec: Mapping[str, Any], rng: np.random.Generator) -> None:
        self.spec = spec
        self.components: list[Component] = []
        self._count: dict[str, int] = {}
        n = spec["n_bays"]
        work = list(spec["bay_length"])
        stair = spec["stair"]
        if stair and spec["stair_position"] == "start":
            self.lengths = [spec["stair_bay_length"], *work]
            self.stair_index: int | None = 0
        elif stair:
            self.lengths = [*work, spec["stair_bay_length"]]
            self.stair_index = n
        else:
            self.lengths = work
            self.stair_index = None
        self.n_all = len(self.lengths)
        self.x = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.y = {"inner": spec["wall_gap"], "outer": spec["wall_gap"] + spec["bay_width"]}
        shape = (self.n_all + 1, 2, 2)
        self.offset = (
            rng.normal(0.0, spec["jitter"], shape) if spec["jitter"] > 0 else np.zeros(shape)
        )
        lh = spec["lift_height"]
        self.decks = [i * lh for i in range(spec["n_lifts"] + 1)]  # decks[0] = ground
        self.levels: list[tuple[int, float]] = []
        if spec["base_ledger_height"] is not None:
            self.levels.append((0, spec["base_ledger_height"]))
        self.levels += [(i, self.decks[i] - _R) for i in range(1, spec["n_lifts"] + 1)]

    def node(self, col: int, side: str, z: float) -> FloatArray:
        s = 0 if side == "inner" else 1
        dx, dy = self.offset[col, s]
        return _float_array([self.x[col] + dx, self.y[side] + dy, z])

    def add(
        self,
        prefix: str,
        kind: ComponentKind,
        shape: Tube | Board | Stair,
        *,
        bay: int | None = None,
        lift: int | None = None,
        **attrs: Any,
    ) -> str:
        k = self._count.get(prefix, 0) + 1
        self._count[prefix] = k
        cid = f"{prefix}{k}"
        bay_id = None if bay is None else f"B{bay + 1}"
        self.components.append(Component(cid, kind, shape, bay=bay_id, lift=lift, attrs=attrs))
        return cid

    def working(self, j: int) -> bool:
        return j != self.stair_index

    def build(self) -> ScaffoldModel:
        """Every component in id order (uprights, base plates, ledgers, ..., stairs), the bays."""
        upright_ids = self._uprights()
        self._base_plates(upright_ids)
        self._ledgers()
        self._transoms()
        self._guardrails()
        brace_levels = self._brace_levels()
        self._braces(brace_levels)
        self._rakers(brace_levels, upright_ids)
        platforms: dict[tuple[int, int], str] = {}
        for lift in range(1, self.spec["n_lifts"] + 1):
            for j in range(self.n_all):
                if self.working(j):
                    platforms[j, lift] = self._platform(j, lift)
        self._toe_boards()
        stairs: list[str] = []
        if self.stair_index is not None:
            stairs = [
                self._flight(self.stair_index, lift) for lift in range(1, self.spec["n_lifts"] + 1)
            ]
        return ScaffoldModel(
            components=tuple(self.components),
            bays=self._bays(upright_ids, platforms, stairs),
            source=ModelSource.TRUTH,
            metadata={
                "generator": "scaffscan.synth.generate_scaffold",
                "spec": dict(self.spec),
                "defects": [],
            },
        )

    def _uprights(self) -> dict[tuple[int, str], str]:
        """Inner and outer uprights of every column, from the foot to above the top rail."""
        top = self.decks[-1] + self.spec["top_rail"] + UPRIGHT_STUB
        upright_ids: dict[tuple[int, str], str] = {}
        for col in range(self.n_all + 1):
            for side in ("inner", "outer"):
                upright_ids[col, side] = self.add(
                    "U",
                    ComponentKind.UPRIGHT,
                    Tube(self.node(col, side, BASE_HEIGHT), self.node(col, side, top)),
                    side=side,
                    column=col + 1,
                )
        return upright_ids

    def _base_plates(self, upright_ids: Mapping[tuple[int, str], str]) -> None:
        """A square base plate on the ground under every upright."""
        h = BASE_PLATE_SIZE / 2
        for (col, side), uid in upright_ids.items():
            cx, cy, _ = self.node(col, side, 0.0)
            z = BASE_PLATE_THICKNESS
            corners = [
                [cx - h, cy - h, z],
                [cx + h, cy - h, z],
                [cx + h, cy + h, z],
                [cx - h, cy + h, z],
            ]
            self.add(
                "BP",
                ComponentKind.BASE_PLATE,
                Board(_float_array(corners), thickness=BASE_PLATE_THICKNESS),
                upright=uid,
                column=col + 1,
                jack_height=BASE_HEIGHT - BASE_PLATE_THICKNESS,
            )

    def _ledgers(self) -> None:
        """Inner and outer ledgers of every bay at every level (the base frame included)."""
        for lift, z in self.levels:
            for j in range(self.n_all):
                for side in ("inner", "outer"):
                    tube = Tube(self.node(j, side, z), self.node(j + 1, side, z))
                    self.add("L", ComponentKind.LEDGER, tube, bay=j, lift=lift, side=side)

    def _transoms(self) -> None:
        """A transom across every column at every level."""
        for lift, z in self.levels:
            for col in range(self.n_all + 1):
                tube = Tube(self.node(col, "inner", z), self.node(col, "outer", z))
                self.add("T", ComponentKind.TRANSOM, tube, lift=lift, column=col + 1)

    def _guardrails(self) -> None:
        """Top and mid rails of every lift: along the outer face and across both ends."""
        sp = self.spec
        for lift in range(1, sp["n_lifts"] + 1):
            deck = self.decks[lift]
            for rail, dz in (("top", sp["top_rail"]), ("mid", sp["mid_rail"])):
                z = deck + dz
                for j in range(self.n_all):
                    tube = Tube(self.node(j, "outer", z), self.node(j + 1, "outer", z))
                    self.add(
                        "G",
                        ComponentKind.GUARDRAIL,
                        tube,
                        bay=j,
                        lift=lift,
                        side="outer",
                        rail=rail,
                    )
                for j, col in ((0, 0), (self.n_all - 1, self.n_all)):
                    tube = Tube(self.node(col, "inner", z), self.node(col, "outer", z))
                    self.add(
                        "G",
                        ComponentKind.GUARDRAIL,
                        tube,
                        bay=j,
                        lift=lift,
                        side="end",
                        rail=rail,
                        column=col + 1,
                    )

    def _brace_levels(self) -> list[float]:
        """Node heights the braces run between, metres: the base frame (or just above the
        feet), then the ledgers of every lift."""
        sp = self.spec
        z0 = sp["base_ledger_height"] if sp["base_ledger_height"] is not None else BASE_HEIGHT + 0.1
        return [z0] + [self.decks[i] - _R for i in range(1, sp["n_lifts"] + 1)]

    def _braces(self, level_z: Sequence[float]) -> None:
        """A diagonal in the outer face of every braced bay and lift, alternating direction."""
        for b in self.spec["braces"]:
            j = b - 1
            for lift in range(1, self.spec["n_lifts"] + 1):
                lo, hi = (j, j + 1) if lift % 2 else (j + 1, j)
                tube = Tube(
                    self.node(lo, "outer", level_z[lift - 1]), self.node(hi, "outer", level_z[lift])
                )
                self.add("BR", ComponentKind.BRACE, tube, bay=j, lift=lift, side="outer")

    def _rakers(self, level_z: Sequence[float], upright_ids: Mapping[tuple[int, str], str]) -> None:
        """A raker from each chosen outer upright's first lift node down to the ground outside."""
        for c in self.spec["rakers"]:
            col = c - 1
            head = self.node(col, "outer", level_z[1])
            foot = _float_array([head[0], head[1] + self.spec["raker_reach"], 0.0])
            self.add(
                "R",
                ComponentKind.RAKER,
                Tube(head, foot),
                lift=1,
                column=c,
                upright=upright_ids[col, "outer"],
            )

    def _bays(
        self,
        upright_ids: Mapping[tuple[int, str], str],
        platforms: Mapping[tuple[int, int], str],
        stairs: Sequence[str],
    ) -> tuple[Bay, ...]:
        """The bays along +x with their corners on the ground, lifts, uprights and stair."""
        bays = []
        for j in range(self.n_all):
            cols = (j, j + 1, j + 1, j)
            sides = ("inner", "inner", "outer", "outer")
            bays.append(
                Bay(
                    id=f"B{j + 1}",
                    corners=_float_array(
                        [self.node(c, s, 0.0) for c, s in zip(cols, sides, strict=True)]
                    ),
                    lifts=tuple(
                        Lift(lift=i, z=self.decks[i], platform=platforms.get((j, i)))
                        for i in range(1, self.spec["n_lifts"] + 1)
                    ),
                    uprights=tuple(upright_ids[c, s] for c, s in zip(cols, sides, strict=True)),
                    stair=stairs[0] if stairs and j == self.stair_index else None,
                )
            )
        return tuple(bays)

    def _platform(self, j: int, lift: int) -> str:
        sp = self.spec
        z = self.decks[lift]
        x0, x1 = self.x[j] + _R, self.x[j + 1] - _R
        usable = sp["bay_width"] - TUBE_DIAMETER - 0.01
        pw, gap = sp["plank_width"], sp["plank_gap"]
        n = max(1, int(np.floor((usable + gap) / (pw + gap) + 1e-9)))
        total = n * pw + (n - 1) * gap
        y0 = self.y["inner"] + (sp["bay_width"] - total) / 2
        planks = tuple(
            Board(
                _rect(x0, x1, y0 + k * (pw + gap), y0 + k * (pw + gap) + pw, z),
                sp["plank_thickness"],
            )
            for k in range(n)
        )
        board = Board(_rect(x0, x1, y0, y0 + total, z), sp["plank_thickness"], planks=planks)
        return self.add(
            "P", ComponentKind.PLATFORM, board, bay=j, lift=lift, planks=n, plank_width=pw
        )

    def _toe_boards(self) -> None:
        sp = self.spec
        th, t = sp["toe_board_height"], TOE_BOARD_THICKNESS
        yo, yi = self.y["outer"] - _R, self.y["inner"] + _R
        for lift in range(1, sp["n_lifts"] + 1):
            z = self.decks[lift]
            for j in range(self.n_all):
                if not self.working(j):
                    continue
                x0, x1 = self.x[j] + _R, self.x[j + 1] - _R
                c = [[x0, yo, z], [x1, yo, z], [x1, yo, z + th], [x0, yo, z + th]]
                self.add(
                    "TB",
                    ComponentKind.TOE_BOARD,
                    Board(_float_array(c), t),
                    bay=j,
                    lift=lift,
                    side="outer",
                )
            for j, x in ((0, self.x[0] + _R), (self.n_all - 1, self.x[-1] - _R)):
                if not self.working(j):
                    continue
                c = [[x, yi, z], [x, yo, z], [x, yo, z + th], [x, yi, z + th]]
                self.add(
                    "TB",
                    ComponentKind.TOE_BOARD,
                    Board(_float_array(c), t),
                    bay=j,
                    lift=lift,
                    side="end",
                    column=1 if j == 0 else self.n_all + 1,
                )

    def _flight(self, j: int, lift: int) -> str:
        sp = self.spec
        n_risers = max(2, round(sp["lift_height"] / sp["rise"]))
        going = sp["going"]
        run = n_risers * going
        x0, x1 = self.x[j], self.x[j + 1]
        margin = (x1 - x0 - run) / 2
        # odd lifts climb towards the working bays, even lifts away from them
        towards = -1.0 if self.stair_index == self.n_all - 1 else 1.0
        direction = towards if lift % 2 else -towards
        foot_x = (x1 - margin) if direction < 0 else (x0 + margin)
        head_x = foot_x + direction * run
        ya = self.y["inner"] + _R + _STAIR_CLEARANCE
        yb = self.y["outer"] - _R - _STAIR_CLEARANCE
        zf, zh = self.decks[lift - 1], self.decks[lift]
        corners = [[foot_x, ya, zf], [foot_x, yb, zf], [head_x, yb, zh], [head_x, ya, zh]]
        shape = Stair(
            _float_array(corners), n_steps=n_risers - 1, rise=(zh - zf) / n_risers, going=going
        )
        width = yb - ya
        return self.add(
            "S",
            ComponentKind.STAIR,
            shape,
            bay=j,
            lift=lift,
            flight=lift,
            climb=zh - zf,
            tread_size=[width - 2 * STRINGER_SECTION[0], 0.9 * going, TREAD_THICKNESS],
            stringer_section=list(STRINGER_SECTION),
        )


def _float_array(values: Any) -> FloatArray:
    """``values`` as a float64 array."""
    return np.asarray(values, dtype=np.float64)


def _rect(x0: float, x1: float, y0: float, y1: float, z: float) -> FloatArray:
    return _float_array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]])
