"""The package's metadata: one version, an SPDX license, its files."""

import pathlib

import pytest

import adsc_control

tomllib = pytest.importorskip("tomllib")

ROOT = pathlib.Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_the_license_is_an_spdx_expression_with_its_file():
    # the table form ({text = ...}) is deprecated: setuptools warns on
    # every install
    project = PYPROJECT['project']
    assert isinstance(project['license'], str)
    assert project['license'] == "BSD-3-Clause"
    for name in project['license-files']:
        text = (ROOT / name).read_text()
        assert "BSD 3-Clause License" in text


def test_the_version_has_one_home():
    project = PYPROJECT['project']
    assert 'version' not in project and 'version' in project['dynamic']
    attr = PYPROJECT['tool']['setuptools']['dynamic']['version']['attr']
    assert attr == "adsc_control.__version__"
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert f"## [{adsc_control.__version__}] - " in changelog


def test_the_data_file_of_the_report_ships():
    data = PYPROJECT['tool']['setuptools']['package-data']['adsc_control']
    assert "data/*.json" in data
    assert (ROOT / "adsc_control" / "data" / "report.json").is_file()


def applied_warnings(path):
    """What setuptools warns when it applies the pyproject file at `path`
    (as every install does): ``[(category, message)]``."""
    import warnings
    pytest.importorskip("setuptools", minversion="77")
    from setuptools.config.pyprojecttoml import apply_configuration
    from setuptools.dist import Distribution
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        apply_configuration(Distribution(), path)
    return [(w.category, str(w.message)) for w in caught]


def deprecations(found):
    return [m for c, m in found if issubclass(c, DeprecationWarning)
            or "deprecat" in m.lower()]


def test_pyproject_applies_without_a_warning():
    """setuptools validates the file and warns of nothing (deprecated forms
    such as a table-form license warn on every install)."""
    assert applied_warnings(ROOT / "pyproject.toml") == []


def test_the_warning_check_sees_a_table_form_license(tmp_path):
    text = (ROOT / "pyproject.toml").read_text()
    text = text.replace('license = "BSD-3-Clause"',
                        'license = {text = "BSD-3-Clause"}')
    text = "\n".join(line for line in text.splitlines()
                     if not line.startswith("license-files"))
    (tmp_path / "pyproject.toml").write_text(text)
    (tmp_path / "README.md").write_text("x")
    assert deprecations(applied_warnings(tmp_path / "pyproject.toml"))
