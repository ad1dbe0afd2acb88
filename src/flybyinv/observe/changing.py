"""Observations of a body whose mass distribution changes (issue 20).

The reference point is fixed in the body frame B; the centre of mass moves by ``dc`` (B) at
``t_c`` (:class:`flybyinv.dynamics.mass_change.MassChange`), so ``r_o = r_c - R c(t)`` jumps by
``-R dc`` while ``r_c`` stays continuous.
"""

from __future__ import annotations

from ..dynamics.mass_change import MassChange, reference_shift
from .sampling import observe


def observe_with_change(trajectory, body, change: MassChange, **kwargs):
    """:func:`~flybyinv.observe.observe` of a trajectory flown through ``change``
    (:func:`~flybyinv.dynamics.mass_change.propagate_with_change`): ``c = c-`` (``body``'s)
    before ``t_c`` and ``c- + dc`` from it on; options as ``observe`` (one noise stream)."""
    return observe(reference_shift(trajectory, change), body.com_offset, **kwargs)
