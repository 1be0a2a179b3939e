"""Helpers of the rules' tests."""

from dataclasses import replace

from scaffscan.model import ScaffoldModel


def without_first_end(model: ScaffoldModel) -> ScaffoldModel:
    """The scaffold less the guardrails and toe-boards across its first end (column 1)."""
    drop = {
        c.id
        for c in model.components
        if c.attrs.get("side") == "end" and c.attrs.get("column") == 1
    }
    assert drop  # the generator puts end protection there
    return replace(model, components=tuple(c for c in model.components if c.id not in drop))
