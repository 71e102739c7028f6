"""Sphinx configuration of the adsc_control documentation.

Build: ``python -m sphinx -W -b html docs docs/_build/html`` (warnings are
errors). The notebooks of ``notebooks/`` (``docs/notebooks`` is a link to
that folder) and the pages with code cells are executed by myst-nb
whenever Sphinx reads them (every page on a clean build; on a rebuild, the
pages that changed: ``-E`` rereads all).
"""

import os
import pathlib
import sys

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE / '_ext'))

import adsc_control                                    # noqa: E402

project = 'adsc_control'
author = 'adsc_control contributors'
copyright = 'adsc_control contributors, BSD-3-Clause'
release = version = adsc_control.__version__

extensions = [
    'sphinx.ext.autodoc',
    'numpydoc',
    'myst_nb',
    'adsc_docs',
    'mathml',
]

# maths as MathML made at build time (docs/_ext/mathml.py): no script, no
# network
html_math_renderer = 'mathml'

exclude_patterns = ['_build', '**.ipynb_checkpoints', 'Thumbs.db',
                    '.DS_Store']
# the notebooks are read as notebooks, the pages as MyST (text notebooks
# where they carry a kernelspec)
source_suffix = {'.rst': 'restructuredtext', '.md': 'myst-nb',
                 '.ipynb': 'myst-nb'}
root_doc = 'index'

# -- MyST and myst-nb ---------------------------------------------------------
myst_enable_extensions = ['dollarmath', 'amsmath', 'colon_fence', 'deflist']
myst_heading_anchors = 3
nb_execution_mode = 'force'
nb_execution_timeout = 300
nb_execution_raise_on_error = True
nb_execution_show_tb = True
nb_execution_in_temp = False
nb_merge_streams = True
# no widget manager from a CDN (the pages work offline): a widget output
# shows its static fallback (text, or the image the notebook displays)
nb_ipywidgets_js = {}
# the test suite builds from a copy of docs/ whose notebooks it executed
# already (tests/conftest.py): they are rendered as they are
if os.environ.get('ADSC_DOCS_NOTEBOOKS_EXECUTED'):
    nb_execution_excludepatterns = ['notebooks/*']

# -- autodoc and numpydoc -----------------------------------------------------
# members are chosen per module by the api-modules directive (_ext)
autodoc_default_options = {}
autodoc_member_order = 'bysource'
autodoc_typehints = 'none'
default_role = 'py:obj'
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- HTML ---------------------------------------------------------------------
html_theme = 'furo'
html_title = f'adsc_control {release}'
html_static_path = ['_static']
html_css_files = ['adsc.css']
html_show_sourcelink = False

