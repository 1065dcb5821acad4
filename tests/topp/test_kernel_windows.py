"""The windowed reruns and the forward pass's reuse of the backward pass's one-step maps give
bitwise the results of the plain full passes (the solver's exactness rests on that)."""

from __future__ import annotations

import numpy as np
import pytest

from contourfeed.topp import kernels
from contourfeed.topp.kernels.passes import _forward_value
from contourfeed.topp.kernels.stage import _relax
from contourfeed.topp.halfplanes import rows_tuple

from .problems import random_problem


def _full_passes(rows_t, layout, delta, cap, relax):
    """Backward then forward pass recomputing every interval (no reuse)."""
    klo, khi, stage, flags, code, _ = kernels.backward_pass(rows_t, layout, delta, cap, 0.0, relax)
    assert code == kernels.OK
    v = np.zeros(delta.size + 1)
    m = 2 * layout[0].size + 4
    al, be, cs, ga = (np.empty(m) for _ in range(4))
    for k in range(delta.size):
        sq = kernels.fill_stage(rows_t, layout, delta, k, al, be, cs, ga)
        if relax and not sq:
            _relax(al, be, cs, ga)
        lo, hi = kernels.forward_range(al, be, cs, ga, layout[2], v[k], klo[k + 1], khi[k + 1])
        v[k + 1] = _forward_value(lo, hi, klo[k + 1], khi[k + 1])
    return klo, khi, stage, flags, v


@pytest.mark.parametrize("seed", range(6))
def test_reruns_are_bitwise_the_full_passes(seed: int) -> None:
    viscous = seed % 3 == 2
    s, rows = random_problem(seed, n=150 + 20 * seed, viscous=viscous)
    delta = np.diff(s)
    rows_t, layout, _ = rows_tuple(rows, fold=False)
    cap = np.full(s.size, np.inf)
    klo, khi, stage, flags, v = _full_passes(rows_t, layout, delta, cap, False)
    # the forward pass with the backward pass's cached maps
    v_cached, code = kernels.forward_pass(rows_t, layout, delta, klo, khi, 0.0, stage, False)
    assert code == kernels.OK
    np.testing.assert_array_equal(v_cached, v)
    # the cache is used (not on intervals with viscous terms, where the passes go through the
    # projections instead)
    assert viscous or np.any(v[:-1] == stage[:, 4])
    # relaxed non-lattice rows
    assert viscous or np.any(flags & 2)  # non-lattice rows only without viscous terms
    klo_r, khi_r, _, _, v_r = _full_passes(rows_t, layout, delta, cap, True)
    out = kernels.rerun_passes(rows_t, layout, delta, stage, flags, cap, cap, 0.0, 0.0, klo, khi,
                               v, True)
    assert out[3] == kernels.OK
    for got, want in zip(out[:3], (klo_r, khi_r, v_r)):
        np.testing.assert_array_equal(got, want)
    # lowered caps at a few points below the greedy profile
    rng = np.random.default_rng(seed)
    cap_new = cap.copy()
    for k in rng.choice(np.arange(5, s.size - 5), size=3, replace=False):
        cap_new[k] = 0.7 * v[k]
    klo_c, khi_c, _, _, v_c = _full_passes(rows_t, layout, delta, cap_new, False)
    out = kernels.rerun_passes(rows_t, layout, delta, stage, flags, cap, cap_new, 0.0, 0.0, klo,
                               khi, v, False)
    assert out[3] == kernels.OK
    for got, want in zip(out[:3], (klo_c, khi_c, v_c)):
        np.testing.assert_array_equal(got, want)
    assert not np.array_equal(v_c, v)


@pytest.mark.parametrize("seed", [2, 5, 8])
def test_backward_pass_with_known_projections_is_bitwise_the_same(seed: int) -> None:
    """The projections of the viscous intervals taken from an earlier pass (``known``) give the
    sets, stage arrays and flags of a pass that computes them, also with lowered caps."""
    s, rows, *_ = random_problem(seed, n=120, viscous=True)
    delta = np.diff(s)
    rows_t, layout, _ = rows_tuple(rows, fold=False)
    cap = np.full(s.size, np.inf)
    first = kernels.backward_pass(rows_t, layout, delta, cap, 0.0, False)
    assert first[4] == kernels.OK and np.all(first[3] & 1)  # every interval has viscous terms
    v, _ = kernels.forward_pass(rows_t, layout, delta, first[0], first[1], 0.0, first[2], False)
    cap_low = cap.copy()
    cap_low[s.size // 3: s.size // 2] = 0.6 * v[s.size // 3: s.size // 2]
    for caps in (cap, cap_low):
        plain = kernels.backward_pass(rows_t, layout, delta, caps, 0.0, False)
        known = kernels.backward_pass(rows_t, layout, delta, caps, 0.0, False,
                                      np.ascontiguousarray(first[2][:, :4]))
        for got, want in zip(known, plain):
            np.testing.assert_array_equal(got, want)
    # the projections are what the pass would compute: wrong ones would change the sets
    wrong = np.ascontiguousarray(first[2][:, :4] * 0.5)
    changed = kernels.backward_pass(rows_t, layout, delta, cap, 0.0, False, wrong)
    assert not np.array_equal(changed[1], first[1])
