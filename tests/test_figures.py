import matplotlib
import pytest

matplotlib.use('Agg')

from adsc_control.figures import CASE_FIGURES, FIGURES, make_figure


CASE_OF = {k: case for case, ks in CASE_FIGURES.items() for k in ks}


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_figures_are_titled_and_labelled(number, responses):
    fig = make_figure(number, responses[CASE_OF[number]])
    assert fig._suptitle.get_text().startswith(f"Figure {number}.")
    for ax in fig.axes:
        assert '(' in ax.get_xlabel() and ')' in ax.get_xlabel()
        assert '(' in ax.get_ylabel() and ax.get_ylabel().endswith(')')
        assert ax.lines


def test_every_paper_figure_has_a_function():
    assert sorted(FIGURES) == list(range(1, 18))
    assert sorted(k for ks in CASE_FIGURES.values() for k in ks) == list(
        range(1, 18))


def test_make_figure_rejects_unknown_number():
    with pytest.raises(ValueError, match="number must be 1..17; got 18"):
        make_figure(18)
