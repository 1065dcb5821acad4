"""The interpolator over parts much shorter than one servo period: s never goes back.

Regression: a 1.5 um part decelerating into a stop, entered with most of a 1 ms period left,
let RK4 extrapolate behind the part's start. Reference: the exact time of a linear squared feed,
t = 2 L / (sqrt(v0) + sqrt(v1)) per part.
"""

from __future__ import annotations

import numpy as np
import pytest


#: Recorded from an annotated output (LinuxCNC's comp.ngc placed in the Hexaglide's volume):
#: two 1.55 um parts into a stop after 16 mm at 30 in/min, then a rapid; lengths in m and
#: coefficients of P in (m/s)^2.
RECORDED_LENGTHS = [0.009974556675147628, 0.006346899414379936, 1.5502915400311679e-06, 1.5502940799994036e-06,
                    0.023751891210586906]
RECORDED_COEFFICIENTS = [
    [0.00016129, -1.040043163829998e-13, 4.995571827479822e-13, -7.548712453544359e-13, 3.2302727536579496e-13,
     3.629110362365859e-14],
    [0.00016129, 4.024903763756027e-15, -2.5646934428794497e-11, 1.1370780784831988e-10, -1.6369843173942235e-10,
     7.563353341613321e-11],
    [0.00016129, -2.714794751887802e-05, 0.0, 0.0, 0.0, 0.0],
    [0.00013414205248112198, -0.00013415003802179256, -4.037812250454041e-08, 1.2963157834234264e-07,
     -1.1416791786699537e-07, 3.2900002699781064e-08],
    [0.0, 1.5378804042716085, -0.10994223367422591, 0.16327690716480148, -0.16121390696575089, 0.0579664466330024],
]


def test_recorded_short_parts_before_a_stop() -> None:
    from contourfeed.execution.interpolator import execute
    from contourfeed.execution.feedpoly import PiecewiseFeed

    # the first part's length shifts the phase of the servo steps against the short parts
    for shift in np.linspace(0.0, 0.0127e-3, 101):
        lengths = np.array(RECORDED_LENGTHS)
        lengths[0] += shift
        breaks = np.concatenate([[0.0], np.cumsum(lengths)])
        feed = PiecewiseFeed(breaks, np.array(RECORDED_COEFFICIENTS))
        run = execute(feed, period=1e-3)
        assert np.all(np.diff(run.s) >= 0.0), shift
        assert np.all((run.s >= breaks[run.part] - 1e-15) & (run.s <= breaks[run.part + 1] + 1e-15))
        # RK4 at 1 ms over steps that span several parts: ~1e-8 (the round trip needs 1e-3)
        assert run.duration == pytest.approx(feed.duration(), rel=1e-6)


@pytest.mark.parametrize("short", [1.5e-6, 1e-7, 4e-6])
def test_short_part_into_a_stop(short: float) -> None:
    from contourfeed.execution.interpolator import execute
    from contourfeed.execution.feedpoly import PiecewiseFeed

    v0 = 0.0127**2  # 30 in/min, squared, (m/s)^2
    lengths = np.array([1.2345e-3, short, 2e-3])
    coefficients = np.zeros((3, 6))
    coefficients[0, 0] = v0  # constant feed
    coefficients[1, :2] = [v0, -v0]  # linear to a stop
    coefficients[2, :2] = [0.0, 0.5]  # from the stop, linear in s
    breaks = np.concatenate([[0.0], np.cumsum(lengths)])
    run = execute(PiecewiseFeed(breaks, coefficients), period=1e-3)
    assert np.all(np.diff(run.s) >= 0.0)
    assert np.all((run.s >= breaks[run.part] - 1e-15) & (run.s <= breaks[run.part + 1] + 1e-15))
    exact = lengths[0] / np.sqrt(v0) + 2 * lengths[1] / np.sqrt(v0) + 2 * lengths[2] / np.sqrt(0.5)
    assert run.duration == pytest.approx(exact, rel=1e-9)
