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
