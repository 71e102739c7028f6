"""Maths in the HTML as MathML, converted at build time: the pages need
no script and no network to show their equations.

Sphinx has no MathML renderer of its own; this one converts each
``math`` and ``math_block`` node with docutils' own LaTeX-to-MathML
converter (``docutils.utils.math.latex2mathml``, pure Python, shipped
with docutils) and browsers show MathML natively (MathML Core). A
formula the converter cannot read fails the build, naming the page and
the formula, instead of showing raw TeX.
"""

from docutils import nodes
from docutils.utils.math import latex2mathml
try:
    from docutils.utils.math import MathError
except ImportError:                                 # docutils < 0.22
    MathError = SyntaxError
from sphinx.errors import ExtensionError
from sphinx.locale import _
from sphinx.util.math import get_node_equation_number


def to_mathml(translator, node, latex, block):
    """`latex` as MathML markup; an ExtensionError naming the source."""
    try:
        return latex2mathml.tex2mathml(latex, as_block=block)
    except (MathError, SyntaxError) as exc:
        where = f"{node.source or translator.builder.current_docname}"
        if node.line:
            where += f":{node.line}"
        raise ExtensionError(
            f"{where}: the formula {latex.strip()!r} cannot be converted "
            f"to MathML: {exc}") from exc


def visit_math(self, node):
    self.body.append(self.starttag(node, 'span', '',
                                   CLASS='math notranslate'))
    self.body.append(to_mathml(self, node, node.astext(), block=False))
    self.body.append('</span>')
    raise nodes.SkipNode


def visit_displaymath(self, node):
    self.body.append(self.starttag(node, 'div', CLASS='math notranslate'))
    if node['number']:
        number = get_node_equation_number(self, node)
        self.body.append(f'<span class="eqno">({number})')
        self.add_permalink_ref(node, _('Link to this equation'))
        self.body.append('</span>')
    parts = [p for p in node.astext().split('\n\n') if p.strip()]
    for part in parts:
        if r'\\' in part and r'\begin' not in part:
            part = r'\begin{aligned}' + part + r'\end{aligned}'
        self.body.append(to_mathml(self, node, part, block=True))
    self.body.append('</div>\n')
    raise nodes.SkipNode


def setup(app):
    app.add_html_math_renderer(
        'mathml', inline_renderers=(visit_math, None),
        block_renderers=(visit_displaymath, None))
    return {'parallel_read_safe': True, 'parallel_write_safe': True}
