"""Compiled kernels for the sequential passes of the solver (numba, cached).

All kernels take the constraints of :class:`~contourfeed.topp.halfplanes.HalfPlanes`:
``alpha v + beta v' + csq sqrt(x) <= gamma`` per interval, x = v (end 0) or v' (end 1).

One-step maps
-------------
``forward_range(k, v)`` is the exact set of v' admissible after v on interval k and
``reverse_range(k, v')`` the exact set of v before v'.  Without a sqrt term in the unknown the
rows are linear in it; a sqrt term in the unknown makes a row quadratic in w = sqrt(unknown),
solved in closed form (:func:`quad_clip`).  A quadratic row with a negative leading coefficient
admits ``w <= r1`` or ``w >= r2``; where both pieces meet the current interval the upper piece
is kept.  That can only drop speeds with ``w <= r1 <= |C| / |A|``, i.e. sd below about
``viscous * q' * 2 Δ / m``: a sliver next to standstill (and standstill itself, w = 0, is kept
whenever the lower piece is the only one left, so stops remain reachable).

The kernels by job: :mod:`.common` (tolerances, codes), :mod:`.stage` (one interval's
constraints and exact one-step maps), :mod:`.passes` (backward and forward passes),
:mod:`.defects` (lattice-defect repair), :mod:`.rows` (kernels over the whole grid).
"""

from contourfeed.topp.kernels.common import (
    REL_TOL,
    ABS_TOL,
    MERGE_TOL,
    EPS,
    OK,
    EMPTY_INTERVAL,
    EMPTY_CONTROLLABLE,
    START_NOT_CONTROLLABLE,
    END_CAP,
)
from contourfeed.topp.kernels.stage import (
    quad_clip,
    fill_stage,
    forward_range,
    reverse_range,
    linear_projection,
    sqrt_projection,
    stage_projections,
    stage_backward_at,
    stage_backward,
)
from contourfeed.topp.kernels.passes import backward_pass, forward_pass
from contourfeed.topp.kernels.defects import (
    window_trial,
    tight_defects,
    rerun_passes,
    resolve_boxes,
)
from contourfeed.topp.kernels.rows import (
    build_half_planes,
    all_projections,
    step_one_curves,
    tightest_rows,
    profile_arrays,
    fold_bounds,
    column_masks,
    duration,
)

__all__ = [
    "REL_TOL",
    "ABS_TOL",
    "MERGE_TOL",
    "EPS",
    "OK",
    "EMPTY_INTERVAL",
    "EMPTY_CONTROLLABLE",
    "START_NOT_CONTROLLABLE",
    "END_CAP",
    "quad_clip",
    "fill_stage",
    "forward_range",
    "reverse_range",
    "linear_projection",
    "sqrt_projection",
    "stage_projections",
    "stage_backward_at",
    "stage_backward",
    "backward_pass",
    "forward_pass",
    "window_trial",
    "tight_defects",
    "rerun_passes",
    "resolve_boxes",
    "build_half_planes",
    "all_projections",
    "step_one_curves",
    "tightest_rows",
    "profile_arrays",
    "fold_bounds",
    "column_masks",
    "duration",
]
