"""A layered left-to-right layout with orthogonal arrows.

The steps of Sugiyama's method, small enough for block diagrams of tens
of boxes: the arrows that close loops are chosen by a depth-first search
from the sources (preferring at each box the successor with the fewest
arrows back into the path so far, so that the forward path reads
reference → controller → actuator → plant); boxes get layers by longest
path and an order within each layer by barycentres; the heights follow
by isotonic regression (the least-squares placement with no overlap).
Arrows between adjacent layers jog on a vertical track of their own in
the gap between; feedback arrows run back in channels below the
diagram, arrows that skip layers in channels above, one channel each,
nested so that they do not cross.

All lengths are in points, y pointing down.
"""

import dataclasses

__all__ = ['Style', 'Layout', 'layout']


@dataclasses.dataclass(frozen=True)
class Style:
    fontsize: float = 9.0
    port_gap: float = 17.0      # between ports on a side of a box
    box_pad: float = 9.0        # text to box edge
    layer_gap: float = 18.0     # the least gap beside the labels
    node_gap: float = 22.0      # between boxes of a layer
    track: float = 7.0          # between vertical tracks of a gap
    channel: float = 15.0       # between feedback channels
    margin: float = 14.0


@dataclasses.dataclass
class Layout:
    boxes: dict         # node key -> (x0, y0, x1, y1)
    routes: list        # per edge: list of (x, y) points, ending at a box
    labels: list        # per edge: (x, y, ha, va) of its label, or None
    width: float
    height: float


def _feedback(keys, edges, weight):
    """Indices of edges that close loops, and a topological order."""
    succ = {k: [] for k in keys}
    for n, e in enumerate(edges):
        succ[e.src].append((e.dst, n))
    w_to = {}
    for e, w in zip(edges, weight):
        w_to[(e.src, e.dst)] = w_to.get((e.src, e.dst), 0) + w
    state, back, post = {}, set(), []
    stack = []

    def visit(v):
        state[v] = 1
        stack.append(v)
        while True:
            for dst, n in succ[v]:
                if state.get(dst) == 1:
                    back.add(n)
            todo = [d for d, _ in succ[v] if d not in state]
            if not todo:
                break
            order = {d: i for i, d in enumerate(keys)}
            w = min(todo, key=lambda d: (sum(w_to.get((d, s), 0)
                                             for s in stack), order[d]))
            visit(w)
        stack.pop()
        state[v] = 2
        post.append(v)

    has_in = {e.dst for e in edges if e.src != e.dst}
    roots = [k for k in keys if k.startswith(('in:', 'open:'))] + \
        [k for k in keys if k not in has_in] + list(keys)
    for k in roots:
        if k not in state:
            visit(k)
    return back, post[::-1]


def _pav(desired, gaps):
    """Least-squares y with y[i+1] - y[i] >= gaps[i] (isotonic)."""
    off = [0.0]
    for g in gaps:
        off.append(off[-1] + g)
    z = [d - o for d, o in zip(desired, off)]
    blocks = []                 # [mean, count]
    for v in z:
        blocks.append([v, 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            v2, c2 = blocks.pop()
            v1, c1 = blocks.pop()
            blocks.append([(v1 * c1 + v2 * c2) / (c1 + c2), c1 + c2])
    out = []
    for v, c in blocks:
        out += [v] * c
    return [v + o for v, o in zip(out, off)]


def _crossings(layers, pos, fwd):
    total = 0
    for a in range(len(fwd)):
        for b in range(a + 1, len(fwd)):
            (u1, v1), (u2, v2) = fwd[a], fwd[b]
            if layers[u1] == layers[u2] and layers[v1] == layers[v2]:
                if (pos[u1] - pos[u2]) * (pos[v1] - pos[v2]) < 0:
                    total += 1
    return total


def layout(nodes, edges, sizes, label_width, style=Style()):
    """Place `nodes` (with `sizes`: key -> (w, h)) and route `edges`.

    `label_width(edge)` is the width of an edge's label in points.
    """
    kind = {n.key: n.kind for n in nodes}
    keys = [n.key for n in nodes if n.kind != 'output']
    exits = {n for n, e in enumerate(edges) if kind[e.dst] == 'output'}
    inner = [n for n in range(len(edges)) if n not in exits]
    back, topo = _feedback(keys, [edges[n] for n in inner],
                           [len(edges[n].signals) for n in inner])
    back = {inner[i] for i in back}

    # layers: longest path; sources pulled next to what they feed
    layer = {k: 0 for k in keys}
    fwd = [(e.src, e.dst) for n, e in enumerate(edges)
           if n not in back and n not in exits]
    for k in topo:
        for u, v in fwd:
            if u == k:
                layer[v] = max(layer[v], layer[k] + 1)
    preds = {k: [u for u, v in fwd if v == k] for k in keys}
    succs = {k: [v for u, v in fwd if u == k] for k in keys}
    for k in topo[::-1]:
        if not preds[k] and succs[k]:
            layer[k] = min(layer[v] for v in succs[k]) - 1
    low = min(layer.values())
    layer = {k: v - low for k, v in layer.items()}
    nlayers = max(layer.values()) + 1

    # order within layers: barycentres, the best of a few sweeps
    columns = [[k for k in keys if layer[k] == L] for L in range(nlayers)]
    pos = {k: i for col in columns for i, k in enumerate(col)}
    best = (_crossings(layer, pos, fwd), dict(pos))
    for sweep in range(4):
        down = sweep % 2 == 0
        seq = range(1, nlayers) if down else range(nlayers - 2, -1, -1)
        for L in seq:
            nbrs = preds if down else succs
            col = columns[L]
            bary = {k: (sum(pos[u] for u in nbrs[k]) / len(nbrs[k])
                        if nbrs[k] else pos[k]) for k in col}
            col.sort(key=lambda k: bary[k])
            pos.update({k: i for i, k in enumerate(col)})
        c = _crossings(layer, pos, fwd)
        if c < best[0]:
            best = (c, dict(pos))
    pos = best[1]
    for col in columns:
        col.sort(key=lambda k: pos[k])

    # heights: each box near the mean of its neighbours, no overlaps
    w = {k: sizes[k][0] for k in keys}
    h = {k: sizes[k][1] for k in keys}
    y = {}
    for col in columns:
        top = 0.0
        for k in col:
            y[k] = top + h[k] / 2
            top += h[k] + style.node_gap
    for sweep in range(5):
        down = sweep % 2 == 0
        seq = range(nlayers) if down else range(nlayers - 1, -1, -1)
        for L in seq:
            col = columns[L]
            nbrs = preds if down else succs
            want = [sum(y[u] for u in nbrs[k]) / len(nbrs[k])
                    if nbrs[k] else y[k] for k in col]
            gaps = [(h[a] + h[b]) / 2 + style.node_gap
                    for a, b in zip(col, col[1:])]
            y.update(zip(col, _pav(want, gaps)))

    # edges: 'fwd' (next layer), 'back' (channel below), 'over' (above)
    kinds = []
    for n, e in enumerate(edges):
        if n in exits:
            kinds.append('exit')
            continue
        d = layer[e.dst] - layer[e.src]
        kinds.append('back' if d <= 0 else 'fwd' if d == 1 else 'over')
    # nested channels: the shorter inside; of equal ones, the one from
    # (back) or to (over) the lower box inside, so that none cross
    channel = {}
    for what, end in (('back', 'src'), ('over', 'dst')):
        mine = [n for n in range(len(edges)) if kinds[n] == what]
        mine.sort(key=lambda n: (abs(layer[edges[n].dst]
                                     - layer[edges[n].src]),
                                 -y[getattr(edges[n], end)], n))
        channel.update({n: k for k, n in enumerate(mine)})

    # ports: sides ordered so that nested channels do not cross
    def side_key(n, other):
        if kinds[n] == 'over':
            return (0, -channel[n], 0)
        if kinds[n] == 'back':
            return (2, -channel[n], 0)
        if kinds[n] == 'exit':
            return (1.5, n, 0)
        return (1, y[other], pos[other])

    in_ports = {k: [] for k in kind}
    out_ports = {k: {} for k in kind}
    for n, e in enumerate(edges):
        if n not in exits:
            in_ports[e.dst].append((side_key(n, e.src), n))
        key = side_key(n, e.dst)
        have = out_ports[e.src].get(e.port)
        out_ports[e.src][e.port] = min(have, key) if have else key
    port_in, port_out = {}, {}

    def place_ports(k):
        top = y[k] - h[k] / 2
        ins = sorted(in_ports[k])
        for i, (_, n) in enumerate(ins):
            port_in[n] = top + (i + 1) * h[k] / (len(ins) + 1)
        outs = sorted(out_ports[k], key=lambda p: out_ports[k][p])
        for i, p in enumerate(outs):
            port_out[(k, p)] = top + (i + 1) * h[k] / (len(outs) + 1)

    for k in keys:
        place_ports(k)
    # straighten: each box where its arrows in arrive level (down), then
    # the sources where their arrows out leave level (up)
    ins_of = {k: [n for n in range(len(edges)) if kinds[n] == 'fwd'
                  and edges[n].dst == k] for k in keys}
    outs_of = {k: [n for n in range(len(edges)) if kinds[n] == 'fwd'
                   and edges[n].src == k] for k in keys}
    for down in (True, False):
        for L in (range(nlayers) if down else range(nlayers - 1, -1, -1)):
            col = columns[L]
            want = []
            for k in col:
                if down and ins_of[k]:
                    d = [port_out[(edges[n].src, edges[n].port)]
                         - (port_in[n] - y[k]) for n in ins_of[k]]
                elif not down and not ins_of[k] and outs_of[k]:
                    d = [port_in[n] - (port_out[(k, edges[n].port)] - y[k])
                         for n in outs_of[k]]
                else:
                    d = [y[k]]
                want.append(sum(d) / len(d))
            gaps = [(h[a] + h[b]) / 2 + style.node_gap
                    for a, b in zip(col, col[1:])]
            y.update(zip(col, _pav(want, gaps)))
            for k in col:
                place_ports(k)
    # open ends sit level with the port they meet, where there is room
    for n, e in enumerate(edges):
        if kinds[n] != 'fwd':
            continue
        for end, ypos in ((e.src, port_in[n]),
                          (e.dst, port_out[(e.src, e.port)])):
            if kind[end] == 'block':
                continue
            col = columns[layer[end]]
            free = all(abs(ypos - y[k]) >= (h[k] + h[end]) / 2 + 2
                       for k in col if k != end)
            if free:
                y[end] = ypos
                place_ports(end)

    # vertical tracks in each gap g (right of layer g)
    src_tracks = [[] for _ in range(nlayers)]
    mid_tracks = [[] for _ in range(nlayers)]
    dst_tracks = [[] for _ in range(nlayers + 1)]    # index: layer of dst
    label_w = [0.0] * nlayers
    for n, e in enumerate(edges):
        ls, ld = layer[e.src], layer.get(e.dst)
        if kinds[n] == 'exit':
            label_w[ls] = max(label_w[ls], label_width(e) + style.track)
            continue
        ys, yd = port_out[(e.src, e.port)], port_in[n]
        if kinds[n] == 'fwd':
            label_w[ls] = max(label_w[ls], label_width(e))
            if abs(ys - yd) > 2.0:
                mid_tracks[ls].append(((1, -ys) if yd > ys else (0, ys), n))
        else:
            c = channel[n]
            src_tracks[ls].append(((0, -c) if kinds[n] == 'over'
                                   else (1, c), n))
            dst_tracks[ld].append(((1, c) if kinds[n] == 'over'
                                   else (0, -c), n))
    for t in src_tracks + mid_tracks + dst_tracks:
        t.sort()

    # columns and gaps, left to right
    x_track, label_x, col_x = {}, {}, []
    x = style.margin
    lead = len(dst_tracks[0])
    x += lead * style.track
    for i, (_, n) in enumerate(dst_tracks[0]):
        x_track[(n, 'dst')] = style.margin + (i + 0.5) * style.track
    for L in range(nlayers):
        width = max(w[k] for k in columns[L])
        col_x.append((x, x + width))
        x += width + style.track / 2
        for i, (_, n) in enumerate(src_tracks[L]):
            x_track[(n, 'src')] = x + (i + 0.5) * style.track
        x += len(src_tracks[L]) * style.track + style.track / 2
        label_x[L] = x
        if label_w[L]:
            x += label_w[L] + style.track
        for i, (_, n) in enumerate(mid_tracks[L]):
            x_track[(n, 'mid')] = x + (i + 0.5) * style.track
        x += len(mid_tracks[L]) * style.track
        if L < nlayers - 1:
            x += style.layer_gap
            for i, (_, n) in enumerate(dst_tracks[L + 1]):
                x_track[(n, 'dst')] = x + (i + 0.5) * style.track
            x += len(dst_tracks[L + 1]) * style.track + style.track / 2
    width = x + style.margin

    boxes = {}
    for k in keys:
        x0, x1 = col_x[layer[k]]
        if kind[k] == 'input':
            boxes[k] = (x1, y[k] - h[k] / 2, x1, y[k] + h[k] / 2)
        elif kind[k] == 'output':
            boxes[k] = (x0, y[k] - h[k] / 2, x0, y[k] + h[k] / 2)
        else:
            cx = (x0 + x1) / 2
            boxes[k] = (cx - w[k] / 2, y[k] - h[k] / 2,
                        cx + w[k] / 2, y[k] + h[k] / 2)

    # channels
    top = min(boxes[k][1] for k in keys)
    bottom = max(boxes[k][3] for k in keys)
    ch_y = {}
    for n in channel:
        step = (channel[n] + 1) * style.channel
        ch_y[n] = bottom + step if kinds[n] == 'back' else top - step

    routes, labels = [], []
    fs = style.fontsize
    for n, e in enumerate(edges):
        xs, ys = boxes[e.src][2], port_out[(e.src, e.port)]
        lx = max(label_x[layer[e.src]], xs + 3)
        if kinds[n] == 'exit':
            routes.append([(xs, ys), (lx + label_width(e) + style.track,
                                      ys)])
            labels.append((lx, ys - 2, 'left', 'bottom'))
            continue
        xd, yd = boxes[e.dst][0], port_in[n]
        if kinds[n] == 'fwd':
            if (n, 'mid') in x_track:
                xt = x_track[(n, 'mid')]
                pts = [(xs, ys), (xt, ys), (xt, yd), (xd, yd)]
            else:
                pts = [(xs, ys), (xd, ys)]
            labels.append((lx, ys - 2, 'left', 'bottom'))
        else:
            a, b, c = x_track[(n, 'src')], x_track[(n, 'dst')], ch_y[n]
            pts = [(xs, ys), (a, ys), (a, c), (b, c), (b, yd), (xd, yd)]
            if kinds[n] == 'back':
                labels.append((b + 4, c - 2, 'left', 'bottom'))
            else:
                labels.append((b - 4, c + 2 + fs * 0.1, 'right', 'top'))
        routes.append(pts)

    # shift everything down below the top channels (and a title line)
    ys_all = [p[1] for r in routes for p in r] + \
        [v for b in boxes.values() for v in (b[1], b[3])]
    y_min = min(ys_all) - 2 * fs - style.margin
    y_max = max(ys_all) + style.margin
    dy = -y_min
    boxes = {k: (b[0], b[1] + dy, b[2], b[3] + dy) for k, b in boxes.items()}
    routes = [[(px, py + dy) for px, py in r] for r in routes]
    labels = [(lx, ly + dy, ha, va) for lx, ly, ha, va in labels]
    return Layout(boxes, routes, labels, width, y_max - y_min)
