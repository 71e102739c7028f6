"""Block diagrams drawn from any interconnection.

`block_diagram` draws a `control.InterconnectedSystem` (the paper's loop,
a loop with ``extra=`` blocks, a `fault_chain`, a user's own
`control.interconnect`) or a single block as a textbook block diagram:
one box per block with its name and the paper's equation numbers, arrows
labelled with the signals they carry (vector signals such as
``theta1[0..k]`` bundled as ``theta1``), feedback routed back below the
diagram, fault blocks in another colour. The layout is a small layered
layout of our own (``adsc_control.diagram._layout``); the drawing is
plain matplotlib.
"""

import functools
import io
import pathlib

import matplotlib
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.patches import Circle, Polygon, Rectangle
from matplotlib.textpath import TextToPath

import control

from ._graph import read
from ._layout import Style, layout

__all__ = ['block_diagram', 'BlockDiagram', 'DETAILS']

#: The values of `block_diagram`'s `detail`.
DETAILS = ('blocks', 'signals')

_FILL = '#eaf1fb'
_FILL_NESTED = '#f2f2f2'
_FILL_FAULT = '#fbdcc9'
_EDGE = '#2c3e50'
_EDGE_FAULT = '#b03a2e'
_ARROW = '#34495e'
_LABEL = '#1f4e79'
_HIGHLIGHT = '#d35400'
_FORMATS = {'.svg': 'svg', '.png': 'png', '.pdf': 'pdf'}


@functools.lru_cache(maxsize=4096)
def _text_width(text, size, bold=False):
    prop = FontProperties(size=size, weight='bold' if bold else 'normal')
    w, _, _ = _TO_PATH.get_text_width_height_descent(text, prop, ismath=False)
    return w * 1.04 + 1.0      # room for the viewer's own font


_TO_PATH = TextToPath()


class BlockDiagram:
    """A drawn block diagram: shown as SVG, saved as SVG, PNG or PDF.

    Attributes
    ----------
    figure : matplotlib.figure.Figure
        The drawing (sized in points: one unit of its axes is 1 pt).
    blocks : list of dict
        Each box: ``name``, ``equation`` (the paper's numbers, or ''),
        ``fault`` (True for a fault block), ``highlight`` (True for a
        block named in `highlight`).
    arrows : list of tuple
        ``(source, destination, label)`` of each arrow between boxes and
        of each open arrow in (source ``None``) or out (destination
        ``None``).
    detail : str
        'blocks' or 'signals'.
    """

    def __init__(self, figure, blocks, arrows, detail, name):
        self.figure = figure
        self.blocks = blocks
        self.arrows = arrows
        self.detail = detail
        self.name = name

    def __repr__(self):
        return (f"<BlockDiagram of '{self.name}': {len(self.blocks)} blocks,"
                f" {len(self.arrows)} arrows>")

    def _print(self, target, fmt, **kwargs):
        kwargs.setdefault('dpi', 150)
        meta = {'svg': {'Date': None}, 'pdf': {'CreationDate': None}}
        if fmt in meta:
            kwargs.setdefault('metadata', meta[fmt])
        # text stays text in SVG: searchable, and editable in a drawing tool
        with matplotlib.rc_context({'svg.fonttype': 'none',
                                    'svg.hashsalt': 'adsc_control'}):
            self.figure.savefig(target, format=fmt, **kwargs)

    def to_svg(self):
        """The diagram as SVG text."""
        buf = io.BytesIO()
        self._print(buf, 'svg')
        return buf.getvalue().decode('utf-8')

    def _repr_svg_(self):
        return self.to_svg()

    def save(self, path, **kwargs):
        """Save to `path`; its suffix (.svg, .png, .pdf) picks the format.

        Keywords go to `matplotlib.figure.Figure.savefig` (``dpi`` for
        PNG, 150 by default).
        """
        path = pathlib.Path(path)
        fmt = _FORMATS.get(path.suffix.lower())
        if fmt is None:
            raise ValueError(f"path must end in .svg, .png or .pdf; got "
                             f"{str(path)!r}")
        self._print(path, fmt, **kwargs)
        return path


def _highlights(highlight, nodes):
    """The keys of the boxes named in `highlight` (by name or path)."""
    if highlight is None:
        return set()
    names = [highlight] if isinstance(highlight, str) else highlight
    if not isinstance(names, (list, tuple, set, frozenset)) or not all(
            isinstance(n, str) for n in names):
        raise TypeError(f"highlight must be a block name or a list of block "
                        f"names; got {highlight!r}")
    boxes = [n for n in nodes if n.kind == 'block']
    keys = set()
    for name in names:
        hit = {n.key for n in boxes if name in (n.key, n.label)}
        if not hit:
            known = ', '.join(sorted({n.label for n in boxes}))
            raise ValueError(f"highlight names no block of the diagram: "
                             f"{name!r} (the blocks: {known})")
        keys |= hit
    return keys


def _check(sys, detail, faults, equations):
    if not isinstance(sys, control.InputOutputSystem):
        raise TypeError(f"sys must be a control.InputOutputSystem (an "
                        f"interconnection or a block); got {sys!r}")
    if not isinstance(detail, str) or detail not in DETAILS:
        raise ValueError(f"detail must be 'blocks' or 'signals'; got "
                         f"{detail!r}")
    if isinstance(faults, str) or not all(isinstance(f, str)
                                          for f in faults):
        raise TypeError(f"faults must be a sequence of block names; got "
                        f"{faults!r}")
    if equations is not None and not (
            isinstance(equations, dict)
            and all(isinstance(v, str) for v in equations.values())):
        raise TypeError(f"equations must be a dict of block name to text; "
                        f"got {equations!r}")


def block_diagram(sys, detail='blocks', *, faults=(), equations=None,
                  highlight=None, fontsize=9.0):
    """Draw an interconnection as a textbook block diagram.

    Each block is a box with its name and, for the blocks of this
    library, the paper's equation numbers; each arrow is labelled with the
    signals it carries, vector signals bundled (``theta1`` for
    ``theta1[0..k]``). Loops close with feedback arrows routed back below
    the diagram; arrows that skip layers run above it. Fault blocks are
    filled in another colour. Inputs of `sys`, and block inputs that
    nothing feeds (marked "(open)"), enter from the left; outputs of `sys`
    that no block reads leave to the right.

    Parameters
    ----------
    sys : control.InputOutputSystem
        An interconnection (from `control.interconnect`,
        `adsc_closed_loop`, `fault_chain`, ...) or a single block.
    detail : {'blocks', 'signals'}, optional
        'blocks' (default): one box per subsystem of `sys` (a nested
        interconnection such as a `fault_chain` is one box) and one arrow
        per pair of boxes, labelled with all its signals. 'signals':
        nested interconnections opened down to their blocks, and one
        arrow per signal.
    faults : sequence of str, optional
        Names of further blocks to mark as faults (the faults of
        `adsc_control.faults` are marked without it).
    equations : dict, optional
        Text to show under a block's name, by block name, in place of the
        paper's equation numbers (``{'actuator': '(48)'}``).
    highlight : str or list of str, optional
        A block name, or a list of them, to draw emphasised: a thick
        coloured border (SVG id ``highlight:<name>``) and a coloured
        title. With ``detail='signals'`` a nested block may also be named
        by its path (``'fault_chain/bias'``).
    fontsize : float, optional
        Size of the labels, in points.

    Returns
    -------
    BlockDiagram
        Shown as SVG in Jupyter; ``.save('loop.svg')`` (or .png, .pdf)
        writes it; ``.figure`` is the matplotlib Figure.

    Raises
    ------
    TypeError
        If `sys` is not a python-control system, or
        `highlight` is not a name or a list of names.
    ValueError
        If `detail` is not 'blocks' or 'signals', or `highlight` names a
        block the diagram does not draw.

    Examples
    --------
    >>> from adsc_control import paper_case
    >>> from adsc_control.diagram import block_diagram
    >>> d = block_diagram(paper_case(1).closed_loop)
    >>> d
    <BlockDiagram of 'adsc': 9 blocks, 20 arrows>
    >>> [b['name'] for b in d.blocks if b['fault']]
    ['fault']
    >>> ('plant', 'controller', 'x1, x2, x3') in d.arrows
    True

    In a notebook, ``d`` alone shows the drawing; ``d.save('loop.pdf')``
    writes it.
    """
    _check(sys, detail, faults, equations)
    nodes, edges = read(sys, detail, faults, equations)
    marked = _highlights(highlight, nodes)
    style = Style(fontsize=fontsize, port_gap=max(17.0, 1.9 * fontsize),
                  channel=max(15.0, 1.7 * fontsize))
    fs = fontsize

    def lines(node):
        out = [(node.label, fs + 1, True)]
        if node.equation:
            out.append((node.equation, fs - 0.5, False))
        if node.note:
            out.append((node.note, fs - 1.5, False))
        return out

    n_in, n_out = {}, {}
    for e in edges:
        n_in[e.dst] = n_in.get(e.dst, 0) + 1
        n_out.setdefault(e.src, set()).add(e.port)
    sizes = {}
    for node in nodes:
        ports = max(n_in.get(node.key, 0), len(n_out.get(node.key, ())), 1)
        if node.kind != 'block':
            sizes[node.key] = (0.0, style.port_gap)
            continue
        text = lines(node)
        w = max(_text_width(t, s, b) for t, s, b in text) + 2 * style.box_pad
        h_text = sum(1.35 * s for _, s, _ in text) + 2 * style.box_pad
        sizes[node.key] = (max(w, 4 * fs),
                           max(ports * style.port_gap, h_text))

    place = layout(nodes, edges, sizes,
                   lambda e: _text_width(e.label, fs), style)

    fig = Figure(figsize=(place.width / 72, place.height / 72))
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, place.width)
    ax.set_ylim(place.height, 0)
    ax.set_axis_off()
    ax.text(style.margin, style.margin * 0.5, sys.name, fontsize=fs + 2,
            ha='left', va='top', color=_EDGE, gid='title')
    blocks = []
    for node in nodes:
        if node.kind != 'block':
            continue
        x0, y0, x1, y1 = place.boxes[node.key]
        fill = _FILL_FAULT if node.fault else \
            _FILL_NESTED if node.nested else _FILL
        ax.add_patch(Rectangle(
            (x0, y0), x1 - x0, y1 - y0, facecolor=fill,
            edgecolor=_EDGE_FAULT if node.fault else _EDGE,
            linewidth=1.6 if node.fault else 1.0,
            linestyle='--' if node.nested else '-',
            gid=('fault:' if node.fault else 'block:') + node.key))
        lit = node.key in marked
        if lit:
            ax.add_patch(Rectangle(
                (x0, y0), x1 - x0, y1 - y0, facecolor='none',
                edgecolor=_HIGHLIGHT, linewidth=3.0, zorder=3,
                gid='highlight:' + node.key))
        text = lines(node)
        total = sum(1.35 * s for _, s, _ in text)
        ty = (y0 + y1) / 2 - total / 2
        for t, s, bold in text:
            ax.text((x0 + x1) / 2, ty + 0.675 * s, t, fontsize=s,
                    ha='center', va='center',
                    color=_HIGHLIGHT if lit and bold else _EDGE,
                    fontweight='bold' if bold else 'normal')
            ty += 1.35 * s
        blocks.append(dict(name=node.label, equation=node.equation,
                           fault=node.fault, highlight=lit))
    if any(b['fault'] for b in blocks):
        lx = place.width - style.margin
        ax.text(lx, style.margin * 0.5, 'fault', fontsize=fs - 1,
                ha='right', va='top', color=_EDGE_FAULT)
        sw = _text_width('fault', fs - 1) + 4
        ax.add_patch(Rectangle((lx - sw - fs, style.margin * 0.5),
                               fs * 0.9, fs * 0.9, facecolor=_FILL_FAULT,
                               edgecolor=_EDGE_FAULT, gid='legend:fault'))

    kind = {n.key: n for n in nodes}
    arrows, seen, branch = [], set(), {}
    head = 0.55 * fs
    for e, pts, lab in zip(edges, place.routes, place.labels):
        xs, ys = zip(*pts)
        ax.plot(xs, ys, color=_ARROW, linewidth=1.0,
                linestyle=(0, (3, 2)) if e.dashed else '-',
                solid_joinstyle='miter', gid=f'arrow:{e.src}->{e.dst}')
        (xa, ya), (xb, yb) = pts[-2], pts[-1]
        sx = 1.0 if xb >= xa else -1.0
        ax.add_patch(Polygon([(xb, yb), (xb - sx * head, yb - head / 2.6),
                              (xb - sx * head, yb + head / 2.6)],
                             closed=True, facecolor=_ARROW,
                             edgecolor='none'))
        spot = (e.label, round(lab[0]), round(lab[1]))
        if spot not in seen:
            seen.add(spot)
            ax.text(lab[0], lab[1], e.label, fontsize=fs, ha=lab[2],
                    va=lab[3], color=_LABEL, gid=f'label:{e.src}->{e.dst}')
        branch.setdefault(e.port, []).append(pts)
        src = kind[e.src].label if kind[e.src].kind == 'block' else None
        dst = kind[e.dst].label if kind[e.dst].kind == 'block' else None
        arrows.append((src, dst, e.label))
    # a dot where a signal branches off a shared line
    for group in branch.values():
        if len(group) < 2:
            continue
        y0 = group[0][0][1]
        turns = [pts[1][0] if len(pts) > 2 else pts[-1][0] for pts in group]
        for x in sorted(set(turns))[:-1]:
            ax.add_patch(Circle((x, y0), 0.22 * fs, facecolor=_ARROW,
                                edgecolor='none'))
    return BlockDiagram(fig, blocks, arrows, detail, sys.name)
