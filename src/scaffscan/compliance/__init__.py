"""Design compliance: judge every designed component against the as-built scan.

:func:`check_compliance` matches a design (already aligned into the as-built frame, see
:mod:`scaffscan.register`) with the detected as-built model and says, for every designed
component, ``present``, ``deviates`` (with the deviation and the tolerance it broke),
``missing`` (the scan saw the place and nothing is there) or ``not_observed`` (the scan did not
see it, or saw points there that resolved into nothing), and lists every as-built component not
in the design as ``extra``. :class:`ComplianceTolerances` holds what a user tunes;
:class:`EvidenceParams` how the design is anchored and the evidence weighed.
"""

from scaffscan.compliance._check import check_compliance
from scaffscan.compliance._params import EvidenceParams
from scaffscan.compliance._types import Compliance, ComplianceItem, ComplianceTolerances, Verdict

__all__ = [
    "Compliance",
    "ComplianceItem",
    "ComplianceTolerances",
    "EvidenceParams",
    "Verdict",
    "check_compliance",
]
