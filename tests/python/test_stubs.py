"""The committed stubs of qdmp._core and qdmp._robot are what the built modules give (`make stubs` regenerates them)."""

import stubs


def test_committed_stubs_match_the_built_module():
    generated, committed = stubs.generate(), stubs.committed()
    assert sorted(generated) == sorted(committed)
    for name in generated:
        assert generated[name] == committed[name], f"{name} is out of date: run `make stubs`"
