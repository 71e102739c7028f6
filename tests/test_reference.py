import math

import pytest

from adsc_control import reference_signal


def test_reference_outputs():
    ref = reference_signal(math.sin, math.cos)
    assert ref.ninputs == 0 and ref.nstates == 0
    assert ref.output_labels == ['yd', 'dyd']
    yd, dyd = ref.output(1.3, [], [])
    assert yd == pytest.approx(math.sin(1.3)) and dyd == pytest.approx(
        math.cos(1.3))


def test_reference_constant():
    ref = reference_signal(2.0, 0.0)
    assert list(ref.output(7.0, [], [])) == [2.0, 0.0]


def test_reference_bad_callable():
    with pytest.raises(TypeError, match="yd must be a number or a callable"):
        reference_signal(lambda t, x: t, math.cos)
