"""The renderer's own tests, which fredholm's plugin leaves alone."""


def test_own_unit_test():
    assert 1 + 1 == 2
