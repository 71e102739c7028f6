"""Every warning the package issues is an AdscWarning, so users can filter
ours as a group."""

import ast
import pathlib
import warnings

import pytest

import adsc_control as ac
from adsc_control import exceptions

PACKAGE = pathlib.Path(ac.__file__).parent


def warn_calls(tree):
    """The ``warnings.warn(...)`` calls of a module's syntax tree."""
    for node in ast.walk(tree):
        if (isinstance(node, ast.Call)
                and isinstance(node.func, ast.Attribute)
                and node.func.attr == 'warn'
                and isinstance(node.func.value, ast.Name)
                and node.func.value.id == 'warnings'):
            yield node


def category(call):
    """The category a warn call names (positional or keyword), or None."""
    if len(call.args) >= 2:
        arg = call.args[1]
    else:
        arg = next((k.value for k in call.keywords if k.arg == 'category'),
                   None)
    return getattr(arg, 'id', None)


def test_the_scan_finds_a_missing_category():
    tree = ast.parse("import warnings\nwarnings.warn('x')\n"
                     "warnings.warn('y', category=CacheWarning)\n")
    assert [category(c) for c in warn_calls(tree)] == [None, 'CacheWarning']


@pytest.mark.parametrize(
    "path", sorted(PACKAGE.rglob("*.py")),
    ids=lambda p: str(p.relative_to(PACKAGE)))
def test_every_warning_of_the_package_is_an_adsc_warning(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for call in warn_calls(tree):
        name = category(call)
        assert name in exceptions.__all__, (
            f"{path.name}:{call.lineno} warns with {name or 'UserWarning'}, "
            f"not one of adsc_control.exceptions")


@pytest.mark.parametrize("name", exceptions.__all__)
def test_categories_are_adsc_warnings_and_exported(name):
    cls = getattr(exceptions, name)
    assert issubclass(cls, ac.AdscWarning)
    assert issubclass(cls, UserWarning)
    assert getattr(ac, name) is cls


def test_a_paper_assumption_warning_is_filtered_as_ours():
    with pytest.warns(ac.ParameterWarning, match=r"rho = 1\.5 > 1"):
        ac.actuator_fault(t1=1.0, rho=1.5)
    with warnings.catch_warnings():
        warnings.simplefilter('error', ac.AdscWarning)
        with pytest.raises(ac.ParameterWarning):
            ac.actuator_fault(t1=1.0, rho=1.5)
