"""The committed table of quat::omega_map_gain is what its generator gives
(`python tests/python/gain_table.py --write` rewrites it), and the
generator's truncation bound holds."""

import gain_table


def test_committed_table_matches_its_generator():
    assert gain_table.committed() == gain_table.header(), "run python tests/python/gain_table.py --write"


def test_truncation_is_below_rounding():
    assert gain_table.remainder_bound(gain_table.series()) < 1e-17
