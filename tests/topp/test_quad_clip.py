"""The closed-form clip of a viscous row (a quadratic in w = sqrt(v)) near its roots."""

import numpy as np

from contourfeed.topp import kernels


def test_upper_piece_kept_when_bound_rounds_below_its_root() -> None:
    """-w^2 + 3 w <= 2 admits w <= 1 or w >= 2 (x = w^2 <= 1 or x >= 4). A bound hi one
    rounding step below the root x = 4 (as the reverse map computes it) still meets the upper
    piece: the clip must give x ~ 4, not the lower piece x <= 1, which other rows may exclude."""
    hi = 4.0 * (1.0 - 4e-16)
    lo, up = kernels.quad_clip(0.0, hi, -1.0, 3.0, 2.0)
    assert abs(lo - 4.0) <= 1e-14 and abs(up - hi) == 0.0
    assert lo <= up + kernels.REL_TOL * 4.0
    # well below the root the lower piece is the admissible one
    lo, up = kernels.quad_clip(0.0, 3.9, -1.0, 3.0, 2.0)
    assert lo == 0.0 and np.isclose(up, 1.0, rtol=1e-15)
