"""The rules: one small registered class per check, all run, every finding collected.

Every rule reads the :class:`~scaffscan.rules._base.Scene` and its pack :class:`Limit`, and
yields findings. Where a check needs a component that is not there, the bay's coverage decides
between *missing* (the frame around the place was seen) and ``not_observed`` (it was not).
Measured values are metres and degrees; a value within the scene's tolerance of its limit is
not reported, because the measurement cannot tell it from the limit.

Importing this module registers the rules, one module per idea, in the order they run (and
their findings are listed): platforms, bay sizes, side protection, the frame, stairs and
access. A new rule goes in the module of its idea; a new module adds its line here.
"""

# the order of these lines is the order the rules run in: keep it
# isort: off
from scaffscan.rules import _platforms  # noqa: F401  (platform_present ... wall_gap)
from scaffscan.rules import _bays  # noqa: F401  (bay_length, bay_width, lift_height)
from scaffscan.rules import _protection  # noqa: F401  (guardrail_present ... toe_board_height)
from scaffscan.rules import _frame  # noqa: F401  (upright_plumb, scaffold_lean, base_jack, bracing)
from scaffscan.rules import _access  # noqa: F401  (stair_rise, access)
# isort: on

__all__: list[str] = []
