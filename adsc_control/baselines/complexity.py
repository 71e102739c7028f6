"""The explosion of complexity, measured: backstepping against DSC.

For each order n, `complexity_table` derives backstepping of
``model(n)`` (`adsc_control.baselines.backstepping`) and writes the
paper's DSC law (`dsc_law_expression`), and measures, for each:

- the size of u: `sympy.count_ops` of the expression tree (what the
  "explosion of complexity" is about), and of the code actually
  generated, after common-subexpression elimination (CSE);
- the time to derive and generate the code;
- the cost of one call of the generated law, and of the *whole*
  controller per right-hand-side evaluation: for backstepping the law
  block alone (it needs nothing else), for DSC the law block with its
  n fuzzy approximators (output f̂_i and adaptive law dθ̂_i/dt over the
  m^i rules of each) and its n - 1 filters. The approximators are most
  of DSC's real cost, and they grow geometrically with n too.
"""

import dataclasses
import timeit
from functools import partial

import numpy as np
import sympy as sp

from ._common import positive_int
from .backstepping import (StrictFeedbackModel, _bs_output,
                           backstepping_law, chain_model)
from .codegen import generate

__all__ = ['dsc_law_expression', 'ComplexityTable', 'complexity_table',
           'COLUMNS']


# -- the DSC law, symbolically, for comparison --------------------------------

def dsc_law_expression(n):
    """The paper's law u (15), (29), (40)-(41) in sympy.

    In the symbols of the controller's inputs (``x1..xn``, ``yd``,
    ``dyd``, ``y2d..ynd``, ``f1_hat..fn_hat``), its state ``delta_hat``
    and its gains (``c1..cn``, ``eps1..``, ``mu``, ``vartheta``,
    ``tau2..``, ``b0``). Every step uses the filter's dy_id/dt =
    (ψ_id - y_id)/τ_i: nothing is differentiated.

    Returns
    -------
    (u, args) : (sympy.Expr, tuple of sympy.Symbol)

    Examples
    --------
    >>> u, args = dsc_law_expression(1)
    >>> u * args[-1] / args[4]
    -c1*(x1 - yd) + dyd - f1_hat - mu*tanh(mu*(x1 - yd)/vartheta)
    """
    n = positive_int("n", n)
    x = sp.symbols(f'x1:{n + 1}', real=True)
    yd, dyd = sp.symbols('yd dyd', real=True)
    yf = sp.symbols([f'y{i}d' for i in range(2, n + 1)], real=True)
    fh = sp.symbols([f'f{i}_hat' for i in range(1, n + 1)], real=True)
    dh = sp.Symbol('delta_hat', real=True)
    c = sp.symbols(f'c1:{n + 1}', positive=True)
    eps = sp.symbols([f'eps{i}' for i in range(1, n)], positive=True)
    tau = sp.symbols([f'tau{i}' for i in range(2, n + 1)], positive=True)
    mu, vt = sp.symbols('mu vartheta', positive=True)
    b0 = sp.Symbol('b0', real=True, nonzero=True)
    S = [x[0] - yd]
    dyref = dyd
    for i in range(1, n):
        psi = -fh[i - 1] - eps[i - 1] * sp.tanh(eps[i - 1] * S[-1] / vt) \
            - c[i - 1] * S[-1] + dyref
        if i > 1:
            psi -= S[-2]
        dyref = (psi - yf[i - 1]) / tau[i - 1]
        S.append(x[i] - yf[i - 1])
    alpha = fh[n - 1] + mu * sp.tanh(mu * S[-1] / vt) + c[n - 1] * S[-1] \
        - dyref
    if n > 1:
        alpha += S[-2]
    u = -dh * alpha / b0
    args = (tuple(x) + (yd, dyd) + tuple(yf) + tuple(fh) + (dh,) + tuple(c)
            + tuple(eps) + (mu, vt) + tuple(tau) + (b0,))
    return u, args


# -- the table ----------------------------------------------------------------

#: The measured columns: (key, label of `to_pandas`, of `format`).
COLUMNS = (
    ('ops', 'ops, tree (count)', 'ops tree'),
    ('ops_cse', 'ops, CSE (count)', 'ops CSE'),
    ('generate_s', 'generation (s)', 'gen s'),
    ('eval_us', 'law (µs/call)', 'law us'),
    ('controller_us', 'whole controller (µs/evaluation)', 'ctrl us'),
)


@dataclasses.dataclass(frozen=True)
class ComplexityTable:
    """Size, generation time and cost of two laws, order by order.

    Attributes
    ----------
    orders : tuple of int
    rows : tuple of dict
        One per (order, law): ``order``, ``law`` ('backstepping' or
        'dsc'), ``ops`` (`sympy.count_ops` of u's expression tree),
        ``ops_cse`` (of the generated code, after common-subexpression
        elimination: for backstepping the code of z_1..z_n, α_1..α_n
        that the block runs, for DSC of u), ``generate_s`` (symbolic
        derivation plus code generation, s), ``eval_us`` (one call of
        the generated law, µs, best of `repeat`), ``controller_us`` (the
        whole controller's Python callbacks per right-hand-side
        evaluation, µs, best of `repeat`) and ``rules`` (fuzzy rules the
        controller adapts: 0 for backstepping, Σ m^i for DSC).
    """

    orders: tuple
    rows: tuple

    def column(self, law, key):
        """One column of one law, in order of `orders`."""
        return [r[key] for r in self.rows if r['law'] == law]

    def growth(self, law, key='ops'):
        """Ratios key(n+1) / key(n) of one law (default: tree ops)."""
        ops = self.column(law, key)
        return [b / a for a, b in zip(ops[:-1], ops[1:])]

    def format(self):
        """The table as text, one line per order."""
        keys = [k for k, _, _ in COLUMNS]
        short = [s for _, _, s in COLUMNS]
        head = f"{'n':>3}  " + "".join(f"{'BS ' + s:>14}" for s in short) \
            + "  " + "".join(f"{'DSC ' + s:>14}" for s in short)
        lines = [head]
        bs = [r for r in self.rows if r['law'] == 'backstepping']
        ds = [r for r in self.rows if r['law'] == 'dsc']
        for a, b in zip(bs, ds):
            cells = [_cell(a, k) for k in keys]
            more = [_cell(b, k) for k in keys]
            lines.append(f"{a['order']:>3}  " + "".join(f"{c:>14}"
                                                        for c in cells)
                         + "  " + "".join(f"{c:>14}" for c in more))
        return "\n".join(lines)

    def as_dict(self):
        """The table as JSON-ready data."""
        return dict(orders=list(self.orders), rows=[dict(r)
                                                    for r in self.rows])

    def to_pandas(self):
        """The table as a pandas DataFrame, one row per order.

        Columns ``n`` and, for each law ('backstepping', 'DSC'), the
        measured quantities with their units in the names (e.g.
        ``'backstepping ops, tree (count)'``, ``'DSC whole controller
        (µs/evaluation)'``), and ``'DSC rules (count)'``.
        """
        import pandas as pd
        data = {'n': list(self.orders)}
        for law, label in (('backstepping', 'backstepping'), ('dsc', 'DSC')):
            for key, name, _ in COLUMNS:
                data[f'{label} {name}'] = self.column(law, key)
        data['DSC rules (count)'] = self.column('dsc', 'rules')
        return pd.DataFrame(data)

    def figure(self):
        """Size, generation time and cost per order, log scale."""
        import matplotlib.figure
        from matplotlib.ticker import MaxNLocator
        fig = matplotlib.figure.Figure(figsize=(11, 3.6),
                                       layout='constrained')
        axes = fig.subplots(1, 3)
        panels = ((('ops', 'tree'), ('ops_cse', 'CSE')),
                  (('generate_s', None),),
                  (('eval_us', 'law'), ('controller_us', 'whole controller')))
        labels = ('size of u (sympy count_ops)', 'generation time (s)',
                  'cost per call (µs)')
        for ax, panel, label in zip(axes, panels, labels):
            for law, color in (('backstepping', 'C0'), ('dsc', 'C1')):
                name = 'backstepping' if law == 'backstepping' \
                    else 'DSC (paper)'
                for (key, what), style in zip(panel, ('o-', 's--')):
                    ax.semilogy(self.orders, self.column(law, key), style,
                                color=color, label=name if what is None
                                else f'{name}, {what}')
            ax.set_xlabel('order n (dimensionless)')
            ax.xaxis.set_major_locator(MaxNLocator(integer=True))
            ax.set_ylabel(label)
            ax.grid(True, which='both', alpha=0.3)
            ax.legend(fontsize='small')
        fig.suptitle('Explosion of complexity: backstepping against DSC')
        return fig


def _cell(row, key):
    v = row[key]
    if isinstance(v, int):
        return str(v)
    return f"{v:.3f}" if key == 'generate_s' else f"{v:.3g}"


def _best(call, repeat, number):
    return min(timeit.repeat(call, number=number, repeat=repeat)) / number


def _eval_cost(fn, nargs, repeat, points=8):
    """One call of a generated law, µs: over the points of
    `_bs_controller_cost` (arguments in [0.5, 1.5]), best of `repeat`."""
    args = [[1.0 + float(v) for v in p]           # Python floats, as
            for p in _points(np.random.default_rng(0), points, nargs,
                             0.5)]                  # the blocks pass

    def run():
        for a in args:
            fn(*a)
    return _best(run, repeat, 25) / points * 1e6


def _points(rng, count, size, scale=1.0):
    return [rng.uniform(-scale, scale, size) for _ in range(count)]


def _bs_controller_cost(law, repeat, points=8):
    """The backstepping block's output callback per evaluation, µs."""
    n = law.n
    keys = tuple(f'c{i}' for i in range(1, n + 1))
    params = {**dict(zip(keys, [2.0] * n)), 'b0': law.model.b}
    out = partial(_bs_output, law=law.function, n=n, keys=keys)
    inputs = [1.0 + u for u in _points(np.random.default_rng(0), points,
                                       2 * n + 1, 0.5)]
    x = np.zeros(0)

    def run():
        for u in inputs:
            out(0.0, x, u, params)
    return _best(run, repeat, 25) / points * 1e6


def _dsc_controller_cost(n, repeat, points=8):
    """The paper's controller (law, approximators, filters) per
    evaluation, every block's output then every update, µs; and the
    number of rules it adapts."""
    from ..design import default_design
    design = default_design(n)
    loop = _blocks(design)
    rng = np.random.default_rng(0)
    cases = []
    for _ in range(points):
        one = []
        for block in loop:
            x = np.full(block.nstates, 0.025)
            if block.name == 'controller':
                x[:] = 1.0
            one.append((block, x, rng.uniform(-1, 1, block.ninputs)))
        cases.append(one)

    def run():
        for one in cases:
            for block, x, u in one:
                block.outfcn(0.0, x, u, block.params)
            for block, x, u in one:
                if block.nstates:
                    block.updfcn(0.0, x, u, block.params)
    rules = sum(b.nstates for b in loop if b.name.startswith('approx'))
    return _best(run, repeat, 1) / points * 1e6, rules


def _blocks(design):
    """The controller's blocks of a design: law, approximators, filters."""
    from ..controller import adsc_controller
    from ..filters import dsc_filter
    from ..fuzzy import fuzzy_approximator
    n = design.n
    blocks = [adsc_controller(design)]
    blocks += [fuzzy_approximator(design.basis(i), design.Phi[i - 1],
                                  design.eta[i - 1], design.theta0[i - 1])
               for i in design.approximated_steps]
    blocks += [dsc_filter(design.tau[i - 2], index=i)
               for i in range(2, n + 1)]
    return blocks


def complexity_table(orders=range(2, 8), model=chain_model, repeat=5):
    """Measure the explosion of complexity against DSC.

    For each order n: the size of the final control law u (sympy
    `count_ops` of the expression tree, and of the generated code after
    common-subexpression elimination), the time to generate it (the
    symbolic derivation plus elimination and compilation), the cost of
    one call of the generated law and of the whole controller per
    right-hand-side evaluation, for backstepping of `model(n)` and for
    the paper's DSC law with `default_design(n)` (Case 1's parameters:
    5 memberships per input, so m^i = 5^i rules at step i).

    Parameters
    ----------
    orders : iterable of int, optional
        Orders n >= 1 (default 2..7; n = 7 takes about 10 s).
    model : callable, optional
        ``model(n) -> StrictFeedbackModel`` (default `chain_model`, the
        family of Case 1's plant (61)).
    repeat : int, optional
        Timing repeats; the best is kept (default 5).

    Returns
    -------
    ComplexityTable

    Examples
    --------
    >>> table = complexity_table(orders=[2, 3], repeat=1)
    >>> table.column('backstepping', 'ops'), table.column('dsc', 'ops')
    ([40, 152], [27, 41])
    """
    orders = tuple(positive_int("orders", n) for n in orders)
    if not orders:
        raise ValueError("orders must hold at least one order; got none")
    if not callable(model):
        raise TypeError(f"model must be a callable model(n) returning a "
                        f"StrictFeedbackModel; got {model!r}")
    repeat = positive_int("repeat", repeat)
    rows = []
    for n in orders:
        m = model(n)
        if not isinstance(m, StrictFeedbackModel) or m.n != n:
            raise TypeError(f"model({n}) must return a StrictFeedbackModel "
                            f"of order {n}; got {m!r}")
        law = backstepping_law(m, count=True)
        fn = law.function
        rows.append(dict(order=n, law='backstepping',
                         ops=int(sp.count_ops(law.u)), ops_cse=fn.ops,
                         generate_s=law.derive_seconds + law.generate_seconds,
                         eval_us=_eval_cost(fn, len(fn.args), repeat),
                         controller_us=_bs_controller_cost(law, repeat),
                         rules=0))
        start = timeit.default_timer()
        u, args = dsc_law_expression(n)
        fn = generate('u', args, u)
        gen = timeit.default_timer() - start
        ops_cse = generate('u', args, u, count=True).ops
        cost, rules = _dsc_controller_cost(n, repeat)
        rows.append(dict(order=n, law='dsc', ops=int(sp.count_ops(u)),
                         ops_cse=ops_cse, generate_s=gen,
                         eval_us=_eval_cost(fn, len(args), repeat),
                         controller_us=cost, rules=int(rules)))
    return ComplexityTable(orders=orders, rows=tuple(rows))
