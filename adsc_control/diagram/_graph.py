"""Reading an interconnection into boxes and labelled arrows.

Only python-control's public description of an interconnection is read:
``syslist``, ``input_offset``, ``output_offset``, ``connect_map``,
``input_map``, ``output_map`` and each subsystem's ``input_labels`` and
``output_labels``. The kind of a block of this library (plant, fault,
approximator, ...) is told by the module of its compiled kernel
(`Block.kernel`), and gives the paper's equation numbers.
"""

import dataclasses
import functools
import re

import numpy as np

import control

__all__ = ['Node', 'Edge', 'read']

_VECTOR = re.compile(r'(.+)\[\d+\]')
_DEFAULT_INPUT = re.compile(r'u\[\d+\]')

# the module of a block's kernel -> what the block is in the paper
_KINDS = {
    'adsc_control.plant': 'plant',
    'adsc_control.faults': 'fault',
    'adsc_control.fuzzy': 'approximator',
    'adsc_control.filters': 'filter',
    'adsc_control.controller': 'controller',
    'adsc_control.reference': 'reference',
}


@dataclasses.dataclass
class Node:
    """A box (a block) or an end of an open arrow (a terminal)."""

    key: str                # unique: the path of names, 'fault_chain/bias'
    label: str              # the name drawn
    kind: str               # 'block', 'input' or 'output'
    equation: str = ''      # '(17)', '(5), (16)', ...
    note: str = ''          # a third line: 'in fault_chain', 'a → b'
    fault: bool = False
    nested: bool = False    # an interconnection drawn as one box
    system: object = None


@dataclasses.dataclass
class Edge:
    """An arrow from a box to a box, carrying named signals."""

    src: str
    dst: str
    signals: tuple          # bundled names, in order
    port: object            # source port: arrows with one key share it
    dashed: bool = False

    @property
    def label(self):
        return ', '.join(self.signals)


def bundle(names):
    """Vector entries ``theta1[0..k]`` as the one name ``theta1``."""
    out = []
    for name in names:
        m = _VECTOR.fullmatch(name)
        base = m.group(1) if m else name
        if base not in out:
            out.append(base)
    return tuple(out)


def _signal(name, gain):
    if gain == 1:
        return name
    if gain == -1:
        return f'-{name}'
    return f'{gain:g}·{name}'


# -- kinds and equations ------------------------------------------------------

def _kernel_function(block):
    kernel = getattr(block, 'kernel', None)
    fn = getattr(kernel, 'output', None)
    while isinstance(fn, functools.partial):
        fn = fn.func
    return fn


def kind_of(block):
    """'plant', 'fault', ... for a block of this library, else None."""
    if isinstance(block, control.InterconnectedSystem):
        kinds = {kind_of(sub) for sub in block.syslist}
        return 'fault' if kinds == {'fault'} else None
    fn = _kernel_function(block)
    return _KINDS.get(getattr(fn, '__module__', None))


def _index(labels, pattern):
    for label in labels:
        m = re.fullmatch(pattern, label)
        if m:
            return int(m.group(1))
    return None


def equation_of(block, kind, n):
    """The paper's equation numbers of a block, or ''."""
    outs = list(block.output_labels)
    if kind == 'plant':
        return '(1)'
    if kind == 'fault':
        fn = _kernel_function(block)
        return '(2)' if getattr(fn, '__name__', '') == \
            '_paper_kernel_output' else ''
    if kind == 'approximator':
        i = _index(outs, r'f(\d+)_hat')
        if i is None:
            return '(5)'
        law = '(16)' if i == 1 else '(42)' if i == n else '(30)'
        return f'(5), {law}'
    if kind == 'filter':
        i = _index(outs, r'y(\d+)d')
        return '(17)' if i == 2 else '(31)' if i else ''
    if kind == 'controller':
        m = sum(bool(re.fullmatch(r'S\d+', s)) for s in outs)
        laws = ['(10)', '(15)'] + (['(29)'] if m > 2 else []) + \
            ['(40)', '(41)', '(43)']
        return ', '.join(laws)
    return ''


def _order_n(systems):
    """The order n of an ADSC loop among `systems`, or None."""
    for s in systems:
        if kind_of(s) == 'plant':
            return sum(bool(re.fullmatch(r'x\d+', x))
                       for x in s.output_labels)
    return None


def _leaves(sys):
    if isinstance(sys, control.InterconnectedSystem):
        for sub in sys.syslist:
            yield from _leaves(sub)
    else:
        yield sys


# -- reading ------------------------------------------------------------------

class _Reader:
    def __init__(self, expand, faults, equations, n):
        self.expand, self.faults, self.equations = expand, faults, equations
        self.n = n
        self.nodes = []
        self.links = []         # (src, signal, dst, input label)

    def box(self, s, key, parent):
        nested = isinstance(s, control.InterconnectedSystem)
        kind = kind_of(s)
        note = ''
        if nested:
            note = ' → '.join(b.name for b in s.syslist)
        elif parent:
            note = f'in {parent}'
        eq = self.equations.get(s.name, equation_of(s, kind, self.n)
                                if not nested else '')
        fault = kind == 'fault' or s.name in self.faults
        self.nodes.append(Node(key, s.name, 'block', eq, note, fault,
                               nested, s))
        feeds = [[(key, label, 1.0)] for label in s.input_labels]
        drivers = [[(key, label, 1.0)] for label in s.output_labels]
        return feeds, drivers

    def read(self, s, key, parent, top=False):
        """(feeds of each input, drivers of each output) of `s`."""
        if not isinstance(s, control.InterconnectedSystem) or \
                not (top or self.expand):
            return self.box(s, key, parent)
        prefix = '' if top else key + '/'
        subs = [self.read(sub, prefix + sub.name, None if top else s.name)
                for sub in s.syslist]
        in_at, out_at = [], []
        for k, sub in enumerate(s.syslist):
            in_at += [(k, a) for a in range(sub.ninputs)]
            out_at += [(k, b) for b in range(sub.noutputs)]
        cm = np.asarray(s.connect_map, dtype=float)
        for i, j in zip(*np.nonzero(cm)):
            k, a = in_at[i]
            m, b = out_at[j]
            for src, signal, g1 in subs[m][1][b]:
                for dst, label, g2 in subs[k][0][a]:
                    self.links.append((src, _signal(signal, g1 * cm[i, j]
                                                    * g2), dst, label))
        im = np.asarray(s.input_map, dtype=float)
        feeds = [[(dst, label, g * im[i, e])
                  for i in np.flatnonzero(im[:, e])
                  for dst, label, g in subs[in_at[i][0]][0][in_at[i][1]]]
                 for e in range(s.ninputs)]
        om = np.asarray(s.output_map, dtype=float)[:, :len(out_at)]
        drivers = [[(src, signal, g * om[o, j])
                    for j in np.flatnonzero(om[o])
                    for src, signal, g in subs[out_at[j][0]][1][out_at[j][1]]]
                   for o in range(s.noutputs)]
        return feeds, drivers


def read(sys, detail, faults=(), equations=None):
    """The boxes and arrows of `sys`: (nodes, edges)."""
    signals = detail == 'signals'
    reader = _Reader(signals, set(faults), dict(equations or {}),
                     _order_n(_leaves(sys)))
    feeds, drivers = reader.read(sys, sys.name, None, top=True)
    nodes, links = reader.nodes, reader.links

    # external inputs and unconnected block inputs: open arrows in
    fed = {(dst, label) for _, _, dst, label in links}
    for e, name in enumerate(sys.input_labels):
        for dst, label, g in feeds[e]:
            if _DEFAULT_INPUT.fullmatch(name):  # python-control's 'u[0]'
                name = label
            (base,) = bundle([name])
            links.append((f'in:{base}', _signal(name, g), dst, label))
            fed.add((dst, label))
    open_ins = []
    for node in list(nodes):
        for label in node.system.input_labels:
            if (node.key, label) not in fed:
                (base,) = bundle([label])
                open_ins.append((f'open:{node.key}:{base}', label,
                                 node.key, label))
    links += open_ins
    terminals = {}
    for src, _, dst, _ in links:
        if src.startswith(('in:', 'open:')) and src not in terminals:
            terminals[src] = Node(src, '', 'input')
    nodes = list(terminals.values()) + nodes

    # system outputs that no block reads: open arrows out
    used = {(src, signal) for src, signal, _, _ in links}
    exits = []
    for o, name in enumerate(sys.output_labels):
        for src, signal, g in drivers[o]:
            if (src, signal) not in used and g != 0:
                exits.append((src, _signal(name, g)))
                used.add((src, signal))

    edges, index = [], {}

    def add(src, dst, signal, port, dashed=False):
        key = (src, dst) if not signals else (src, dst, bundle([signal]))
        if key not in index:
            index[key] = len(edges)
            edges.append(Edge(src, dst, (), port, dashed))
        edge = edges[index[key]]
        edge.signals = bundle(edge.signals + (signal,))

    for src, signal, dst, _ in links:
        port = (src, bundle([signal])) if signals else (src, dst)
        add(src, dst, signal, port, src.startswith('open:'))
    out_nodes = {}
    for src, signal in exits:
        key = f'out:{src}' + (f':{bundle([signal])[0]}' if signals else '')
        if key not in out_nodes:
            out_nodes[key] = Node(key, '', 'output')
        add(src, key, signal, (src, key))
    for edge in edges:
        if edge.src.startswith('open:'):
            edge.signals = tuple(f'{s} (open)' for s in edge.signals)
    return nodes + list(out_nodes.values()), edges
