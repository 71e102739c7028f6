"""Block diagrams: every block and every connected signal drawn, faults
marked, loops closed below, the three file formats, bad input refused."""

import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import control

import adsc_control as ac
from adsc_control import faults
from adsc_control.diagram import BlockDiagram, block_diagram

SVG = '{http://www.w3.org/2000/svg}'


def svg_texts(diagram):
    """The text of every <text> element of the diagram's SVG."""
    root = ET.fromstring(diagram._repr_svg_())
    return [''.join(t.itertext()) for t in root.iter(SVG + 'text')]


def words(diagram):
    """Each comma-separated name of the SVG's texts."""
    return {w.strip() for t in svg_texts(diagram) for w in t.split(',')}


def connected_signals(sys):
    """The signals between subsystems of `sys`, read independently of
    the drawing: sources of the nonzero entries of connect_map, vector
    entries ``w[k]`` as ``w``."""
    labels = [s for sub in sys.syslist for s in sub.output_labels]
    cm = np.asarray(sys.connect_map)
    return {re.sub(r'\[\d+\]$', '', labels[j])
            for j in np.flatnonzero(cm.any(axis=0))}


def rect_fills(diagram):
    """gid -> fill colour of the boxes."""
    out = {}
    for patch in diagram.figure.axes[0].patches:
        gid = patch.get_gid()
        if gid and gid.split(':')[0] in ('block', 'fault'):
            out[gid] = patch.get_facecolor()
    return out


@pytest.fixture(scope='module')
def extra_loop(case1):
    lag = control.nlsys(lambda t, x, u, p: [(u[0] - x[0]) / 0.01],
                        lambda t, x, u, p: x, inputs=['u'],
                        outputs=['u_act'], states=['u_act'],
                        name='actuator')
    sensor = control.nlsys(None, lambda t, x, u, p: u, inputs=['x1'],
                           outputs=['x1_meas'], name='sensor')
    return ac.adsc_closed_loop(
        case1.plant, case1.fault, case1.reference, case1.design,
        extra=[lag, sensor],
        connections=[['fault.u', 'actuator.u_act'],
                     ['controller.x1', 'sensor.x1_meas']])


@pytest.mark.parametrize('detail', ['blocks', 'signals'])
def test_paper_loop_shows_every_block_and_signal(case1, detail):
    loop = case1.closed_loop
    d = block_diagram(loop, detail)
    seen = words(d)
    names = {sub.name for sub in loop.syslist}
    assert names <= seen
    signals = connected_signals(loop)
    assert {'u', 'v', 'x1', 'f1_hat', 'S3', 'y2d', 'psi3d', 'yd'} <= signals
    assert signals <= seen, signals - seen
    # equation numbers where the paper has them
    eq = {b['name']: b['equation'] for b in d.blocks}
    assert eq['plant'] == '(1)' and eq['fault'] == '(2)'
    assert eq['filter2'] == '(17)' and eq['filter3'] == '(31)'
    assert eq['approx1'] == '(5), (16)' and eq['approx3'] == '(5), (42)'
    assert '(41)' in eq['controller'] and eq['reference'] == ''
    assert {'(1)', '(2)', '(17)', '(5), (16)'} <= set(svg_texts(d))


def test_loop_with_extra_blocks(extra_loop):
    d = block_diagram(extra_loop)
    seen = words(d)
    assert {'actuator', 'sensor', 'plant', 'controller'} <= seen
    assert connected_signals(extra_loop) <= seen
    assert {'u_act', 'x1_meas'} <= seen
    arrows = set(d.arrows)
    assert ('actuator', 'fault', 'u_act') in arrows
    assert ('sensor', 'controller', 'x1_meas') in arrows
    assert ('controller', 'actuator', 'u') in arrows
    # the controller reads x1 through the sensor only
    assert ('plant', 'controller', 'x2, x3') in arrows


def test_fault_block_is_marked(case1):
    d = block_diagram(case1.closed_loop)
    assert [b['name'] for b in d.blocks if b['fault']] == ['fault']
    fills = rect_fills(d)
    assert set(fills) >= {'fault:fault', 'block:plant', 'block:controller'}
    fault_fill = fills.pop('fault:fault')
    assert all(not np.allclose(fault_fill, f) for f in fills.values())
    assert 'fault:fault' in d.to_svg()      # the box's id in the SVG


def test_fault_chain_alone_and_nested(case1):
    chain = faults.fault_chain(faults.saturation(-1, 1, t1=0),
                               faults.bias(0.5, t1=0))
    d = block_diagram(chain)
    assert [(b['name'], b['fault']) for b in d.blocks] == \
        [('saturation', True), ('bias', True)]
    assert (None, 'saturation', 'u') in d.arrows       # the chain's input
    assert ('saturation', 'bias', 'v') in d.arrows
    assert ('bias', None, 'v') in d.arrows             # and its output

    loop = ac.adsc_closed_loop(case1.plant, chain, case1.reference,
                               case1.design)
    boxes = block_diagram(loop, 'blocks')
    faulty = [b['name'] for b in boxes.blocks if b['fault']]
    assert faulty == ['fault_chain']
    assert 'saturation → bias' in svg_texts(boxes)
    opened = block_diagram(loop, 'signals')
    names = [b['name'] for b in opened.blocks]
    assert 'fault_chain' not in names
    assert [b['name'] for b in opened.blocks if b['fault']] == \
        ['saturation', 'bias']
    assert ('controller', 'saturation', 'u') in opened.arrows
    assert ('bias', 'plant', 'v') in opened.arrows


def test_vector_signals_are_bundled():
    src = control.nlsys(None, lambda t, x, u, p: np.ones(3), inputs=[],
                        outputs=['w[0]', 'w[1]', 'w[2]'], name='source')
    sink = control.nlsys(None, lambda t, x, u, p: [sum(u)],
                         inputs=['w[0]', 'w[1]', 'w[2]'], outputs=['s'],
                         name='sink')
    sys = control.interconnect([src, sink], inplist=[], outlist=['sink.s'],
                               name='vec')
    for detail in ('blocks', 'signals'):
        d = block_diagram(sys, detail)
        texts = svg_texts(d)
        assert 'w' in texts and not any('w[' in t for t in texts)
        assert [a for a in d.arrows if a[:2] == ('source', 'sink')] == \
            [('source', 'sink', 'w')]


def test_feedback_is_routed_below():
    plant = control.ss(-1, 1, 1, 0, inputs='u', outputs='y', name='P')
    gain = control.ss([], [], [], 2, inputs='e', outputs='u', name='C')
    junction = control.summing_junction(['r', '-y'], 'e', name='sum')
    loop = control.interconnect([plant, gain, junction], inplist=['r'],
                                outlist=['y'], name='user')
    d = block_diagram(loop)
    assert {('sum', 'C', 'e'), ('C', 'P', 'u'), ('P', 'sum', 'y'),
            (None, 'sum', 'r')} <= set(d.arrows)
    ax = d.figure.axes[0]
    lines = {line.get_gid(): line for line in ax.lines}
    bottom = max(p.get_y() + p.get_height() for p in ax.patches
                 if (p.get_gid() or '').startswith('block:'))
    back = lines['arrow:P->sum'].get_ydata()
    assert max(back) > bottom           # below every box (y grows down)
    forward = lines['arrow:sum->C'].get_ydata()
    assert max(forward) < bottom


def test_single_block_is_one_box(case1):
    d = block_diagram(case1.plant)
    assert [b['name'] for b in d.blocks] == ['plant']
    boxes = [g for g in rect_fills(d)]
    assert boxes == ['block:plant']
    assert (None, 'plant', 'v') in d.arrows
    assert {'x1', 'x2', 'x3', 'v'} <= words(d)
    linear = block_diagram(control.tf([1], [1, 1], name='G'))
    assert [b['name'] for b in linear.blocks] == ['G']


@pytest.mark.parametrize('suffix, magic', [
    ('.svg', b'<?xml'), ('.png', b'\x89PNG\r\n\x1a\n'), ('.pdf', b'%PDF-')])
def test_save_by_suffix(case1, tmp_path, suffix, magic):
    d = block_diagram(case1.closed_loop)
    # the suffix is matched in any case: '.PDF' is a PDF
    name = 'loop' + (suffix.upper() if suffix == '.pdf' else suffix)
    path = d.save(tmp_path / name)
    data = path.read_bytes()
    assert len(data) > 1000 and data.startswith(magic)
    if suffix == '.svg':
        assert b'<svg' in data and b'controller' in data


def test_repr_and_figure(case1):
    d = block_diagram(case1.closed_loop)
    assert isinstance(d, BlockDiagram)
    svg = d._repr_svg_()
    assert svg.lstrip().startswith('<?xml') and '</svg>' in svg
    assert d.figure.get_figwidth() > 0
    assert "'adsc'" in repr(d)


def test_save_refuses_other_suffix(case1, tmp_path):
    d = block_diagram(case1.plant)
    with pytest.raises(ValueError, match=r"path must end in .svg, .png or "
                                         r".pdf; got '.*loop\.jpg'"):
        d.save(tmp_path / 'loop.jpg')


@pytest.mark.parametrize('sys', [3, 'plant', None, [1, 2]])
def test_sys_must_be_a_system(sys):
    with pytest.raises(TypeError) as info:
        block_diagram(sys)
    message = str(info.value)
    assert message.startswith('sys must be') and repr(sys) in message


@pytest.mark.parametrize('detail', ['nope', 'Blocks', '', 3, None])
def test_detail_must_be_known(case1, detail):
    with pytest.raises(ValueError) as info:
        block_diagram(case1.plant, detail=detail)
    message = str(info.value)
    assert message.startswith('detail must be') and repr(detail) in message


def test_faults_and_equations_options(case1):
    d = block_diagram(case1.closed_loop, faults=['filter2'],
                      equations={'reference': '(48)'})
    marked = {b['name'] for b in d.blocks if b['fault']}
    assert marked == {'fault', 'filter2'}
    assert {b['name']: b['equation'] for b in d.blocks}['reference'] == \
        '(48)'
    with pytest.raises(TypeError, match="faults must be"):
        block_diagram(case1.plant, faults='fault')
    with pytest.raises(TypeError, match="equations must be"):
        block_diagram(case1.plant, equations={'plant': 1})


def test_unconnected_input_drawn_open():
    a = control.nlsys(None, lambda t, x, u, p: u, inputs=['p', 'q'],
                      outputs=['r'], name='a')
    b = control.nlsys(None, lambda t, x, u, p: u, inputs=['r'],
                      outputs=['s'], name='b')
    with pytest.warns(UserWarning):     # python-control's own warning
        sys = control.interconnect([a, b], inplist=['a.p'],
                                   outlist=['b.s'], name='half')
    d = block_diagram(sys)
    assert (None, 'a', 'q (open)') in d.arrows


def test_highlight_marks_the_named_boxes(case1):
    d = block_diagram(case1.closed_loop, highlight='plant')
    svg = d.to_svg()
    assert 'id="highlight:plant"' in svg
    assert svg.count('highlight:') == 1
    lit = {b['name'] for b in d.blocks if b['highlight']}
    assert lit == {'plant'}
    frames = [p for p in d.figure.axes[0].patches
              if p.get_gid() == 'highlight:plant']
    assert len(frames) == 1 and frames[0].get_linewidth() > 2
    both = block_diagram(case1.closed_loop, highlight=['fault', 'approx1'])
    assert {b['name'] for b in both.blocks if b['highlight']} == \
        {'fault', 'approx1'}
    assert 'highlight:' not in block_diagram(case1.closed_loop).to_svg()


def test_highlight_nested_block_by_path():
    chain = faults.fault_chain(faults.saturation(-1, 1, t1=0),
                               faults.bias(0.5, t1=0))
    d = block_diagram(chain, highlight='bias')
    assert [b['name'] for b in d.blocks if b['highlight']] == ['bias']


@pytest.mark.parametrize('bad, error', [
    (3, TypeError), (['plant', 3], TypeError), ({'plant': 1}, TypeError),
    ('nope', ValueError), (['plant', 'nope'], ValueError)])
def test_highlight_refuses_bad_names(case1, bad, error):
    with pytest.raises(error) as info:
        block_diagram(case1.closed_loop, highlight=bad)
    message = str(info.value)
    assert message.startswith('highlight ')
    if error is ValueError:
        assert "'nope'" in message
