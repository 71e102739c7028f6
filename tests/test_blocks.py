"""The block protocol: declarations, run-time params, copies, threads."""

import ast
import copy
import pathlib
import pickle
import re
import threading

import numpy as np
import pytest

import control
import adsc_control as ac
from adsc_control import blocks
from adsc_control.blocks import Block, block_info

PACKAGE = pathlib.Path(ac.__file__).parent


def short_case(**overrides):
    """Case 1 over 1 s with the fault at 0.5 s: quick, jump included."""
    return ac.paper_case(1, t1=0.5, t_final=1.0, **overrides)


def test_every_factory_returns_a_block():
    case = ac.paper_case(1)
    for sub in case.closed_loop.syslist:
        assert isinstance(sub, Block), sub.name
    for make in list(ac.faults.FAULTS.values()) + list(ac.plants.PLANTS.values()):
        assert isinstance(make(), Block)


@pytest.mark.parametrize("feedthrough, expected", [
    (True, (0, 1)), (False, ()), (['b'], (1,)), (('a', 'b'), (0, 1))])
def test_declared_feedthrough(feedthrough, expected):
    b = Block(None, lambda t, x, u, p: u, inputs=['a', 'b'],
              outputs=['c', 'd'], feedthrough=feedthrough)
    assert block_info(b).feedthrough == expected


@pytest.mark.parametrize("kwargs, err, match", [
    (dict(feedthrough=['z']), ValueError, r"feedthrough names \['z'\]"),
    (dict(breakpoints=[float('nan')]), TypeError, "breakpoints must be"),
    (dict(breakpoints=['not a name']), ValueError, "breakpoints must be"),
    (dict(resets=[(1.0, 3)]), TypeError, "resets entries must be"),
    (dict(validate=5), TypeError, "validate must be callable"),
])
def test_block_rejects_bad_declarations(kwargs, err, match):
    with pytest.raises(err, match=match):
        Block(None, lambda t, x, u, p: u, inputs=['a'], outputs=['c'],
              **kwargs)


def test_breakpoints_read_from_params():
    f = ac.actuator_fault(t1=2.0)
    assert f.event_times() == (2.0,)
    assert f.event_times({'t1': 7.5}) == (7.5,)


def test_plain_systems_get_safe_defaults():
    nl = control.nlsys(None, lambda t, x, u, p: u, inputs=2, outputs=2)
    info = block_info(nl)
    assert info.feedthrough == (0, 1) and info.breakpoints == ()
    tf = control.tf([1.0], [1.0, 1.0])          # strictly proper: no D
    assert block_info(tf).feedthrough == ()


def test_signal_names_have_one_home():
    assert [blocks.x_name(1), blocks.surface_name(2), blocks.virtual_name(3),
            blocks.filtered_name(3), blocks.fhat_name(1),
            blocks.theta_name(2, 4), blocks.param_name('tau', 3),
            blocks.param_name('theta0', 2)] == [
        'x1', 'S2', 'psi3d', 'y3d', 'f1_hat', 'theta2[4]', 'tau3',
        'theta2_0']
    loop = ac.paper_case(1).closed_loop
    assert {'S1', 'S3', 'psi2d', 'y3d', 'f3_hat'} <= set(loop.output_labels)
    assert {'c1', 'eps2', 'tau2', 'tau3', 'Phi3', 'theta1_0', 't1', 'b0',
            'mu', 'vartheta', 'pi', 'eta2'} <= set(loop.params)


def _attribute_assignments(path):
    tree = ast.parse(path.read_text())
    found = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.Assign):
            targets = node.targets
        elif isinstance(node, (ast.AugAssign, ast.AnnAssign)):
            targets = [node.target]
        for target in targets:
            for t in (target.elts if isinstance(target, ast.Tuple)
                      else [target]):
                if isinstance(t, ast.Attribute) and isinstance(
                        t.value, ast.Name):
                    found.append((t.value.id, t.attr))
        if isinstance(node, ast.Call) and getattr(
                node.func, 'id', None) == 'setattr':
            found.append(('setattr', '?'))
    return found


# attribute assignments that are not on control objects: a class's own
# attributes in its methods, thread-local slots, solve_ivp's event flags
ALLOWED = {('self', None),
           ('local', 'rows'), ('local', 'products'),
           ('blowup', 'terminal'), ('spent', 'terminal'),
           # ipywidgets and pandas are driven by attribute assignment
           ('slider', 'tooltip'), ('widget', 'value'), ('entry', 'value'),
           ('frame', 'index'),
           # our own records: the diagram's edges, a run's arrays freed
           ('edge', 'signals'), ('run', 'X'), ('run', 'Y')}


def test_no_attribute_is_set_on_control_objects_after_construction():
    offenders = []
    for path in sorted(PACKAGE.rglob('*.py')):
        for base, attr in _attribute_assignments(path):
            if (base, None) in ALLOWED or (base, attr) in ALLOWED \
                    or attr.startswith('__'):       # a function's own
                continue
            offenders.append(f"{path.relative_to(PACKAGE)}: {base}.{attr}")
    assert not offenders, offenders


def test_no_private_control_names():
    for path in sorted(PACKAGE.rglob('*.py')):
        text = path.read_text()
        assert not re.search(r"\bcontrol\._[a-z]", text) \
            and '._update_params' not in text, path


def test_copy_gets_its_own_budget_and_count():
    case = short_case()
    T = case.timepts()
    with pytest.raises(ac.SimulationError, match="more than 100 right-hand"):
        ac.simulate(case.closed_loop.copy(), T, case.initial_state,
                    max_evaluations=100)
    r = ac.simulate(case.closed_loop.copy(), T, case.initial_state)
    assert r.rhs_evaluations == ac.simulate(
        case.closed_loop, T, case.initial_state).rhs_evaluations > 100


@pytest.mark.parametrize("dump", [copy.deepcopy,
                                  lambda s: pickle.loads(pickle.dumps(s))],
                         ids=['deepcopy', 'pickle'])
def test_copies_simulate_the_same(dump):
    case = short_case()
    T = case.timepts(0.05)
    loop = dump(case.closed_loop)
    assert loop.state_labels == case.closed_loop.state_labels
    assert loop.output_labels == case.closed_loop.output_labels
    a = ac.simulate(case.closed_loop, T, case.initial_state)
    b = ac.simulate(loop, T, case.initial_state)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    plant = dump(case.plant)
    x = np.array([0.3, -0.2, 0.1])
    np.testing.assert_array_equal(plant.dynamics(0.2, x, [1.0]),
                                  case.plant.dynamics(0.2, x, [1.0]))


def test_chain_of_stateful_faults_pickles():
    chain = ac.faults.fault_chain(ac.faults.lock_in_place(t1=2, t2=3),
                                  ac.faults.backlash(t1=6))
    again = pickle.loads(pickle.dumps(chain))
    assert again.params == chain.params
    assert again.state_labels == chain.state_labels


def test_two_threads_give_the_serial_results():
    case = short_case()
    T = case.timepts(0.05)
    serial = ac.simulate(case.closed_loop, T, case.initial_state).outputs
    results, errors = [], []

    def work():
        try:
            for _ in range(20):
                r = ac.simulate(case.closed_loop, T, case.initial_state)
                results.append(r.outputs)
        except Exception as exc:        # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work) for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors
    assert len(results) == 40
    for out in results:
        np.testing.assert_array_equal(out, serial)


def test_memo_is_per_thread_and_not_copied():
    memo = blocks.Memo()
    memo.put('k', 1)
    seen = []
    th = threading.Thread(target=lambda: seen.append(memo.get('k')))
    th.start()
    th.join()
    assert memo.get('k') == 1 and seen == [None]
    assert copy.deepcopy(memo).get('k') is None
    assert pickle.loads(pickle.dumps(memo)).get('k') is None


def test_rename_params():
    lock = ac.faults.lock_in_place(t1=2.0)
    renamed = lock.rename_params({'t1': 'lock_t1'}, name='lock2')
    assert renamed.name == 'lock2' and 'lock_t1' in renamed.params
    assert renamed.event_times() == (2.0, float('inf'))
    # the callbacks read the new key
    assert renamed.output(2.5, [9.0], [1.0])[0] == 9.0
    assert renamed.output(2.5, [9.0], [1.0], params={'lock_t1': 3.0})[0] \
        == 1.0
    with pytest.raises(ValueError, match="has such parameters already"):
        lock.rename_params({'t1': 't2'})


@pytest.mark.parametrize("module, shape, names", [
    ('adsc_control.fuzzy', (3, 5), ('_approx_kernel_output_3x5',
                                    '_approx_kernel_update_3x5')),
    ('adsc_control.controller', (4,), ('_controller_kernel_output_4',
                                       '_controller_kernel_update_4')),
])
def test_kernel_family_names_and_pickles(module, shape, names):
    """A shape's kernels are made once, bound in their module under their
    names, and pickle by name, into a fresh process too."""
    import importlib
    import subprocess
    import sys
    mod = importlib.import_module(module)
    family = {'adsc_control.fuzzy': '_shaped_kernels',
              'adsc_control.controller': '_order_kernels'}[module]
    fns = getattr(mod, family)(*shape)
    assert fns == getattr(mod, family)(*shape)
    assert tuple(f.__name__ for f in fns) == names
    for fn, name in zip(fns, names):
        assert getattr(mod, name) is fn and fn.__qualname__ == name
        assert pickle.loads(pickle.dumps(fn)) is fn
    code = ("import pickle, sys; fn = pickle.loads(sys.stdin.buffer.read()); "
            "print(fn.__module__, fn.__name__)")
    done = subprocess.run([sys.executable, '-c', code], check=True,
                          input=pickle.dumps(fns[1]), capture_output=True)
    assert done.stdout.decode().split() == [module, names[1]]


@pytest.mark.parametrize("name", ['_approx_kernel_bogus_3x5',
                                  '_approx_kernel_output_3y5',
                                  '_approx_kernel_output_', 'nothing'])
def test_kernel_family_unknown_name(name):
    from adsc_control import fuzzy
    with pytest.raises(AttributeError, match=f"has no attribute '{name}'"):
        getattr(fuzzy, name)
