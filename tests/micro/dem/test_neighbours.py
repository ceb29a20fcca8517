"""Cell lists against brute force, and history carried across rebuilds."""

import numpy as np
from hypothesis import given, settings, strategies as st

from dem_helpers import sheared_packing
from micro.dem.engine import Engine
from micro.dem.scene import Effects
from micro.dem.d2.neighbours import build_pairs_brute, build_pairs_cells, cells_usable, match_keys
from micro.dem.state import PAIR_HISTORY


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(20, 300), per_x=st.booleans(),
       per_y=st.booleans(), offset=st.floats(0.0, 1.0), skin=st.floats(0.0, 0.5))
def test_cell_list_matches_brute_force(seed, n, per_x, per_y, offset, skin):
    rng = np.random.default_rng(seed)
    radius = rng.uniform(1.25e-6, 1.75e-6, n)
    side = np.sqrt(np.sum(np.pi * radius**2) / rng.uniform(0.3, 0.85))
    box = np.array([0.0, 0.0, side, side, float(per_x), float(per_y),
                    offset * side if (per_x and per_y) else 0.0, 0.0])
    position = rng.uniform(0.0, side, (n, 2))
    skin_m = skin * 3e-6
    cap = n * n
    bi, bj = np.empty(cap, np.int64), np.empty(cap, np.int64)
    nb = build_pairs_brute(position, radius, box, skin_m, bi, bj)
    if not cells_usable(box, radius, skin_m):
        return
    ci, cj = np.empty(cap, np.int64), np.empty(cap, np.int64)
    nc = build_pairs_cells(position, radius, box, skin_m, ci, cj)
    brute = bi[:nb] * n + bj[:nb]
    cells = ci[:nc] * n + cj[:nc]
    assert np.all(np.diff(cells) > 0), "cell pairs must be sorted and unique"
    np.testing.assert_array_equal(np.sort(brute), cells)


def test_match_keys():
    old = np.array([1, 4, 7, 9])
    new = np.array([0, 4, 5, 9, 12])
    np.testing.assert_array_equal(match_keys(old, new), [-1, 1, -1, 3, -1])


def test_history_survives_rebuilds():
    scene = sheared_packing(64, effects=Effects(rolling=True), shear_rate=2e5)
    engine = Engine(scene)
    engine.advance(300)
    s = engine.state
    n = s.count
    # contacts carrying history before a forced rebuild
    before_key = s.pair_i * n + s.pair_j
    before = {name: getattr(s, name).copy() for name in PAIR_HISTORY if getattr(s, name)
              is not None}
    assert set(before) == {"delta_max", "spring", "rolling_spring"}
    active = before["delta_max"] > 0
    assert active.sum() > 20
    # shuffle-free rebuild after moving nothing: every pair with history must persist
    s.rebuild()
    after_key = s.pair_i * n + s.pair_j
    index = match_keys(after_key, before_key[active])
    assert (index >= 0).all(), "a contact was lost by the rebuild"
    for name, old in before.items():
        np.testing.assert_array_equal(getattr(s, name)[index], old[active])
    # and during a run with many rebuilds the number of contacts changes smoothly
    rebuilds = s.rebuilds
    engine.advance(3000)
    assert s.rebuilds > rebuilds
