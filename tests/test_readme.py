"""README's examples run as written, and its commands are the real ones."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).parent.parent
README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.S)


def test_readme_has_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.parametrize("code", BLOCKS,
                         ids=[f"block{k}" for k in range(len(BLOCKS))])
def test_readme_example_runs(code):
    import matplotlib
    matplotlib.use('Agg')
    exec(compile(code, "README.md", "exec"), {})


def test_readme_commands_are_the_ci_ones():
    """README's test command installs what CI installs and runs pytest as
    CI does."""
    ci = (ROOT / ".ci" / "run").read_text()
    command = re.search(r'pip install -e "(\.\[[\w,]+\])" && '
                        r'\.venv/bin/python -m pytest\n', README)
    assert command, "README gives no test command"
    extras = command.group(1)
    assert {"test", "docs"} <= set(extras[2:-1].split(","))
    assert f'pip install --quiet -e "{extras}"' in ci
    assert re.search(r"^\.venv/bin/python -m pytest$", ci, flags=re.M)


def test_readme_points_only_at_files_in_the_repo():
    for name in re.findall(r"`((?:notebooks|benchmarks|tests|docs|adsc_control)"
                           r"/[\w./-]+)`", README):
        if name.startswith('docs/_build/'):
            continue            # what the documented build command writes
        assert (ROOT / name).exists(), name
