"""Switching conditions and the transition polynomials (paper Sec. 4.3 and 5), for the P3R.

The smooth method moves through four conditions: ``monitoring`` (model 1),
``input_transition`` (model 2, the clearance follows a quintic to the limit),
``avoid_collision`` (model 2, the clearance is held) and ``output_transition``
(model 2, the clearance follows a quartic whose end rate and acceleration are
those of model 1). The abrupt method knows only ``monitoring`` and
``avoid_collision``.

Nothing in them is particular to the P3R: they live in
:mod:`p3rlib.arms.switching`, the generic engine's, and this module re-exports
every name (the same objects), so ``p3rlib.p3r.switching.quintic`` and
``p3rlib.arms.switching.quintic`` are one function.

Examples
--------
>>> from p3rlib.arms import switching as generic
>>> quintic is generic.quintic, CONDITIONS[0]
(True, 'monitoring')
"""

from __future__ import annotations

from ..arms.switching import (
    AVOID_COLLISION,
    CODES,
    CONDITIONS,
    END_TOL,
    INPUT_TRANSITION,
    MONITORING,
    OUTPUT_TRANSITION,
    Transition,
    boundary_values,
    input_transition,
    matched_end_iterates,
    matched_end_value,
    output_transition,
    quartic,
    quartic_coefficients,
    quartic_coefficients_symbolic,
    quintic,
    quintic_coefficients,
    quintic_coefficients_symbolic,
    transition_rows,
    undershoot_margin,
    undershoot_margins,
)

__all__ = [
    "MONITORING",
    "INPUT_TRANSITION",
    "AVOID_COLLISION",
    "OUTPUT_TRANSITION",
    "CONDITIONS",
    "CODES",
    "END_TOL",
    "quintic_coefficients_symbolic",
    "quartic_coefficients_symbolic",
    "quintic_coefficients",
    "quartic_coefficients",
    "transition_rows",
    "Transition",
    "quintic",
    "quartic",
    "input_transition",
    "output_transition",
    "undershoot_margin",
    "undershoot_margins",
    "boundary_values",
    "matched_end_iterates",
    "matched_end_value",
]
