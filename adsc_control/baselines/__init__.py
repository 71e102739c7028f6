"""Baselines and opt-in variants to compare the paper's law with.

Each controller is a block that drops into `adsc_closed_loop` in place
of `adsc_controller`:

=============================  =============================================
factory                        what it is
=============================  =============================================
backstepping_controller        backstepping of a known model, its virtual
                               controls differentiated with sympy and
                               generated into the block (`complexity_table`
                               measures the explosion of complexity)
command_filtered_controller    command-filtered backstepping (Farrell et
                               al. 2009) with `command_filter` blocks, the
                               paper's approximators and δ̂ law
no_compensation_controller     the paper's law, δ̂ held constant
projection_controller          the paper's law, δ̂ projected onto an
                               interval (θ̂_i onto a ball: the option
                               ``theta_max`` of `fuzzy_approximator`)
saturation_aware_controller    the paper's law with an auxiliary system
                               against actuator-limit windup
=============================  =============================================

`compare` runs several on one case (a `Comparison`: table, figure,
DataFrame), converged (rtol 1e-6, atol 1e-9, figures on a fine grid) and
on ``engine='numba'``: every block here has a compiled kernel (the
backstepping law's is generated from the same eliminated sympy
expressions as its Python). `adsc_control.baselines.contenders` states
the rules that match a baseline to the paper's law (the same linearised
per-step gains, the same filter bandwidth, the same peak |u|);
`adsc_control.baselines.case1` is Case 1's comparison. sympy is needed
for the backstepping module.
"""

from .backstepping import (StrictFeedbackModel, strict_feedback_model,
                           chain_model, BacksteppingLaw, backstepping_law,
                           backstepping_controller, reference_derivatives,
                           sympy_reference, T)
from .complexity import dsc_law_expression, ComplexityTable, complexity_table
from .command_filtered import (command_filter, command_filters,
                               command_filtered_controller)
from .no_compensation import no_compensation_controller
from .projection import (ProjectionOptions, projection_options,
                         project_interval, project_ball,
                         projected_approximator, projection_controller,
                         projection_approximators)
from .saturation import saturation_aware_controller
from .contenders import (Contender, paper_contender, backstepping_contender,
                         command_filtered_contender,
                         no_compensation_contender, projection_contender,
                         saturation_aware_contender, nussbaum_contender,
                         barrier_contender, rbf_contender,
                         matched_backstepping_gains, filter_bandwidth,
                         matched_omega, has_kernels)
from .compare import Comparison, compare, compare_case, TOLERANCES
from .case1 import (case1_contenders, case1_scenarios, CASE1_KEYS,
                    CASE1_VARIANT_KEYS, CASE1_OUTPUT_BOUND,
                    CASE1_PEAK_SCALE, CASE1_BEST_BANDWIDTH, BANDWIDTHS,
                    peak_matched_scale, bandwidth_sweep, BandwidthSweep)

__all__ = [
    'StrictFeedbackModel', 'strict_feedback_model', 'chain_model',
    'BacksteppingLaw', 'backstepping_law', 'backstepping_controller',
    'reference_derivatives', 'sympy_reference', 'dsc_law_expression',
    'ComplexityTable', 'complexity_table', 'T', 'command_filter',
    'command_filters', 'command_filtered_controller',
    'no_compensation_controller', 'ProjectionOptions', 'projection_options',
    'project_interval', 'project_ball', 'projected_approximator',
    'projection_controller', 'projection_approximators',
    'saturation_aware_controller', 'Contender', 'Comparison', 'compare',
    'compare_case', 'paper_contender', 'backstepping_contender',
    'command_filtered_contender', 'no_compensation_contender',
    'projection_contender', 'saturation_aware_contender',
    'nussbaum_contender', 'barrier_contender', 'rbf_contender',
    'case1_contenders', 'case1_scenarios', 'CASE1_KEYS',
    'CASE1_VARIANT_KEYS', 'CASE1_OUTPUT_BOUND',
    'CASE1_PEAK_SCALE', 'CASE1_BEST_BANDWIDTH', 'BANDWIDTHS',
    'peak_matched_scale', 'bandwidth_sweep', 'BandwidthSweep',
    'matched_backstepping_gains', 'filter_bandwidth', 'matched_omega',
    'has_kernels', 'TOLERANCES',
]
