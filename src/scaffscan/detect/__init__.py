"""As-built extraction: levelling, tubes, roles, bays and lifts, platforms, toe-boards, stairs."""

from scaffscan.detect._types import Levelled, TubeFit

__all__ = ["Levelled", "TubeFit"]
