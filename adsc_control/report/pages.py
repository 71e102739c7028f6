"""The report's data file, and the marked tables of the Markdown pages
it writes and checks."""

import json
import pathlib
import re

from .render import render
from .tables import _clean

__all__ = ['save', 'load', 'marked', 'rewrite', 'check', 'DATA', 'README',
           'PAGES']

#: The data file.
DATA = pathlib.Path(__file__).parent.parent / 'data' / 'report.json'
#: README of the checkout this module lives in.
README = pathlib.Path(__file__).parent.parent.parent / 'README.md'
#: The Markdown files whose marked tables the report writes and checks.
PAGES = (README, README.parent / 'docs' / 'cases.md',
         README.parent / 'docs' / 'faults.md')
#: A marked table: ``<!-- report:NAME -->`` ... ``<!-- /report:NAME -->``.
_MARK = re.compile(r"(<!-- report:(?P<name>[\w-]+) -->\n)(?P<body>.*?)"
                   r"(<!-- /report:(?P=name) -->)", re.S)


def save(data, path=DATA):
    """Write the data dictionary as JSON (NaN as null)."""
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_clean(data), indent=1, ensure_ascii=False)
                    + "\n", encoding='utf-8')


def load(path=DATA):
    """Read the data file (see `save`)."""
    path = pathlib.Path(path)
    if not path.exists():
        raise FileNotFoundError(f"no data file at {str(path)!r}: run "
                                f"python -m adsc_control.report")
    return json.loads(path.read_text(encoding='utf-8'))


def marked(text):
    """The marked tables of a Markdown text, by name (their bodies)."""
    return {m['name']: m['body'] for m in _MARK.finditer(text)}


def rewrite(text, rendered):
    """`text` with each marked table replaced by its rendering.

    Raises ValueError if `text` marks a table `rendered` lacks.
    """
    missing = sorted(set(marked(text)) - set(rendered))
    if missing:
        raise ValueError(f"text marks table(s) {missing} that the data file "
                         f"does not hold; its tables are {sorted(rendered)}")

    def body(m):
        return m.group(1) + rendered[m['name']] + m.group(4)
    return _MARK.sub(body, text)


def check(data, paths=(README,)):
    """Differences between the marked tables of `paths` and the data.

    Returns a list of messages, empty when every marked table equals its
    rendering; a file with no marked table is one message too.
    """
    rendered = render(data)
    problems = []
    for path in paths:
        path = pathlib.Path(path)
        text = path.read_text(encoding='utf-8')
        found = marked(text)
        if not found:
            problems.append(f"{path.name}: no marked table "
                            f"(<!-- report:NAME -->)")
        for name, body in found.items():
            if name not in rendered:
                problems.append(f"{path.name}: table {name!r} is not in the "
                                f"data file")
            elif body != rendered[name]:
                problems.append(f"{path.name}: table {name!r} differs from "
                                f"the data file; run python -m "
                                f"adsc_control.report --write-readme")
    return problems
