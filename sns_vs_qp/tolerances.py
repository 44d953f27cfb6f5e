"""Every numerical tolerance of the package, in one place.

Each constant says what it compares and the rule that gives its value; the evidence is in
the docs page it names. Methods, metrics and tests import from here; no other module
writes a tolerance of its own.
"""

import numpy as np

#: The largest magnitude of a number the package takes: every entry of a problem (``J``,
#: ``xdd``, ``drift``, ``lower``, ``upper``), of the joint limits and the state given to
#: :func:`~sns_vs_qp.bounds.shape_bounds` (its sampling time T lies in ``[1 / VALUE_LIMIT,
#: VALUE_LIMIT]``), and a number option of a method. Larger numbers are rejected with a
#: ProblemError (MethodError for an option) naming the field, the index and the value, never
#: solved. The rule: far above any physical quantity in SI units (the sets reach 1e6), while
#: products of such numbers (``J J^T``, ``|qdd|^2``) stay far from float64's overflow and
#: BOX_RTOL still means something at that size (docs/library.md).
VALUE_LIMIT = 1e12

#: Relative cut-off on singular values: a singular value ``sigma`` counts for the rank of
#: a matrix ``A`` (and is inverted by the pseudoinverse) when
#: ``sigma > RANK_RTOL * max(1, sigma_max(A_ref))``, where ``A_ref`` is the unprojected
#: matrix the product comes from (``J_k`` for ``J_k P``, the identity for projectors).
RANK_RTOL = 1e-10

#: The rank rule of the SNS family and tp-scaled (linalg.pinv_rank and its mirror in
#: methods/sns/kernel.py): a singular value of ``J_k P`` (of ``(I - W) P`` for the
#: saturations) counts, and is inverted, when ``sigma > SNS_RANK_RTOL * max(1, |J_k|)``. The
#: rule: the condition number kept is at most 1e4, so that two factorizations of one matrix
#: give commands ``eps cond^2 |xdd_k|`` apart, far below SNS_ACCURACY (docs/methods.md,
#: *The rank rule* and *sns and sns-fast*).
SNS_RANK_RTOL = 1e-4

#: The priority guard of SNS and tp-scaled (methods/sns/scaling.keeps_levels): a level's
#: command is taken only when every executed task level above it and itself still meet
#: their scaled tasks, ``|J_j qdd + drift_j - s_j xdd_j| + eps m_j n |J_j|_F |qdd| <=
#: PRIORITY_RTOL (1 + |xdd_j|)`` (the second term the round-off of evaluating ``J_j qdd``):
#: half of SNS_ACCURACY, so that the answer is honest (docs/honesty.md) by construction.
PRIORITY_RTOL = 5e-10

#: The direction rule of SNS and tp-scaled (methods/sns/scaling.followed_scales): a level is
#: executed at a scale s only when what its command misses of the scaled task ``s xdd_k`` is
#: within ``DIRECTION_RTOL (1 + |xdd_k|)``: the priority guard's bound, which then holds the
#: command's whole miss (round-off and what the levels below change included), so that a
#: level is given up only for what it misses itself.
DIRECTION_RTOL = PRIORITY_RTOL

#: The QP presolve's shortcut (methods/qp/presolve.independent_equalities): the m rows of
#: ``A`` are independent by RANK_RTOL, without an SVD, when ``det(S) / tr(S)^(m-1) >
#: FULL_RANK_MARGIN * max(1, tr(S))``, ``S = A A^T``. The left side is a lower bound on
#: ``sigma_min(A)^2`` and ``sigma_max(A)^2 <= tr(S)``, so this says ``sigma_min >= 1e-6
#: max(1, sigma_max)``, 1e4 above RANK_RTOL's cut: far more than the round-off of ``S`` and
#: of its determinant there.
FULL_RANK_MARGIN = 1e-12

#: The QP presolve's rank cut (methods/qp/presolve.independent_equalities), relative to
#: ``max(1, sigma_max)`` of a level's equality rows in unit size: a singular value at or
#: below it is a dependent direction. Looser than RANK_RTOL because a level QP's variables
#: are bounded by a few units, so that such a direction moves the rows by about 1e-7, a
#: tenth of QP_ACCURACY, while the backends stall on equality rows that nearly depend on
#: one another. FULL_RANK_MARGIN's shortcut (sigma_min >= 1e-6 max(1, sigma_max)) stays
#: above this cut.
QP_RANK_RTOL = 1e-7

#: A joint is "at" or "inside" its bound when it is within
#: ``BOX_ATOL + BOX_RTOL * |bound|`` of it. Used by the "limit exceeded" test of
#: Algorithms 1 and 3 and the "saturated" test of Algorithm 4.
BOX_ATOL = 1e-10
BOX_RTOL = 1e-12

#: In Algorithm 2, a component ``a_i`` with ``|a_i| <= SCALE_ATOL * max|a|`` is treated as
#: exactly zero (methods/sns/scaling.read_line): joint i then sets no limit on the scale when
#: ``b_i`` is inside its bounds, and makes the level infeasible when it is not. A scale factor
#: at or below SCALE_ATOL is round-off: the level is not executed (scale 0). Two ``S_max,i``
#: within SCALE_ATOL of each other are a tie (the most critical joint is the first of the
#: tie), and a pass replaces the best command only when its scale is larger by more than
#: SCALE_ATOL (docs/methods.md, *Where the paper is silent*).
SCALE_ATOL = 1e-10

#: sns-optimal: the multiplier ``mu_i`` of a saturated joint (KKT of the largest scale at
#: the vertex where the SNS loop stops) has the wrong sign when it lies beyond
#: ``MULTIPLIER_RTOL * (1 + max|mu|)`` on the wrong side of 0; nearer, it is degenerate.
MULTIPLIER_RTOL = 1e-9

#: Two scales (or task errors) that differ by less than this are the same answer
#: (metrics "agree" and the regression tests).
AGREE_TOL = 1e-6

#: A robot configuration may lie this far outside the joint range [rad] (round-off of an
#: integration step that ends on the limit) before the robot model rejects it.
JOINT_RANGE_ATOL = 1e-9

#: A torque is within its limit when ``|tau_i| <= T_max,i * (1 + TORQUE_RTOL)``: the check
#: of the guaranteed torque box and of the measured break rate of the paper's box.
TORQUE_RTOL = 1e-9

#: The inner box of the torque rows (robots/state.torque_rows) is the guaranteed torque box
#: with its half-widths shrunk by this share about its centre: at the row it touches it
#: leaves ``INNER_BOX_SHRINK T_max``, far above the round-off of its centre ``-M^{-1} n`` and
#: corners (a few ``n eps T_max``), so that the exact check of the Problem (docs/library.md)
#: holds in floats; the box gives up a billionth of its width.
INNER_BOX_SHRINK = 1e-9

#: Agreement of a derivative with its central finite difference (robot Jacobians, drift).
FINITE_DIFFERENCE_ATOL = 1e-6

#: Two exact computations of one quantity in floating point (the Pinocchio model against the
#: DH chain written out, a closed form against brute force) agree to this, relative to the
#: quantity's scale.
EXACT_RTOL = 1e-12


def box_slack(bound):
    """Tolerance on a box bound, ``BOX_ATOL + BOX_RTOL * |bound|`` (array-friendly)."""
    return BOX_ATOL + BOX_RTOL * np.abs(bound)


# --------------------------------------------------------------------------- QP hierarchies
# qp-cascade, qp-lexls and daqp-hier (methods/qp/backends/table.py holds the table that passes
# these to each backend in its own option names).

#: The one accuracy every QP backend is asked for: absolute primal residual, dual residual
#: and duality gap (qpbenchmark's "high accuracy" mapping), relative tolerances 0.
QP_EPS_ABS = 1e-9

#: Wall-clock limit of one backend solve [s]: 100 times the period of a 1 kHz loop, beyond
#: what a level QP of use there takes (docs/qp.md). Passed as the backend's own time-limit
#: option where it has one (osqp, clarabel, daqp); a solve stopped there is a level of status
#: "timeout".
QP_TIME_LIMIT = 0.1

#: proxqp has no time limit: its outer and inner iteration caps bound it instead, at about
#: QP_TIME_LIMIT for the slowest level QP of the sets. The rule: the solved level QPs need a
#: few hundred outer iterations at most; what the caps cut are slow proofs of infeasibility,
#: which become failed levels (scale 0 either way; docs/qp.md, docs/results/qp-sets.md).
PROXQP_MAX_ITER = 1_000
PROXQP_MAX_ITER_IN = 100

#: The benchmark runner's hard time limit of one call [s]: one method on one problem, its
#: timing repeats and its cut stacks included, run in the runner's worker process, which is
#: killed past it (the call's rows then say "timeout"; benchmark/isolation.py). The rule:
#: many times the slowest call of the default sets (the reference's fallback through every
#: backend) and a method's first call in a new worker (docs/benchmark.md, *Isolation*).
CALL_TIME_LIMIT = 30.0

#: Longest wait [s] for a worker process of the benchmark's isolation to start and warm
#: up: a fresh interpreter that imports numpy, the package, its plug-ins and the QP
#: backends, and warms up the methods it will run. The rule: room for sns-fast's first
#: compilation of its kernel on a machine (docs/library.md, *Use in a 1 kHz loop*).
WORKER_STARTUP_LIMIT = 300.0

#: The benchmark runner's timing repeats of a method on a problem stop once its whole calls
#: add up to this [s] (benchmark/runner.py, timed_solve). The rule: a call of two periods of a
#: 1 kHz loop or more is timed well enough by one call (half a period by three), as the set's
#: statistics are over hundreds of problems (docs/benchmark.md).
REPEAT_BUDGET = 0.002

#: A joint whose box is at most QP_FIXED_WIDTH times the largest ``|bound|`` of the problem
#: wide is fixed at the middle of its box and leaves the level QPs (methods/qp/unit_size.py,
#: UnitProblem): a box of width 0 makes some backends stall, and the backends, asked for
#: QP_EPS_ABS in the unit size, could not place the joint inside a box this narrow anyway.
QP_FIXED_WIDTH = QP_EPS_ABS

#: A level's rows are divided by at least QP_ROW_FLOOR times its reach, the largest row sum
#: of ``|J_k|`` in unit size (methods/qp/unit_size.py, UnitProblem.level): a task asked and
#: drifting less than that (an elbow held in its plane: 1e-18) would otherwise get rows of
#: norm up to 1e17, on which proxqp stops at its caps or calls a feasible level infeasible.
#: What the floor costs: QP_EPS_ABS in unit size is then 1e-12 of the reach in the task's units.
QP_ROW_FLOOR = 1e-3

#: The box rows of the level QPs below the first are widened by QP_BOX_MARGIN on each side
#: (unit size, methods/qp/level_qp.py): the command after a level limited by the box lies
#: on some bounds, and rows through the starting point with no slack at all make an exact
#: active set (quadprog) call a feasible level inconsistent. A thousandth of QP_EPS_ABS: what
#: the levels below can gain from it is below the backends' own accuracy; the command is
#: projected back into the box.
QP_BOX_MARGIN = 1e-12

#: A level pins a joint at a bound when the bound's multiplier in the level's QP exceeds
#: this (unit size, where the cascade's scale has cost 1; methods/qp/frozen.py,
#: pinned_joints). A hundred times CASCADE_ALPHA: the shortest-command term alone moves the
#: multipliers by about CASCADE_ALPHA.
QP_PINNED_MULTIPLIER = 1e-3

#: The polish of a level QP (methods/qp/polish.py): a constraint whose multiplier exceeds
#: this is active at the side its sign says, and a multiplier of the polished solution may
#: have the wrong sign by this much. A hundred times QP_EPS_ABS: an interior point stopped at
#: a duality gap of QP_EPS_ABS leaves multipliers of about QP_EPS_ABS / slack on constraints
#: that are not active, under it for any slack above 1e-2.
POLISH_MULTIPLIER = 1e-7

#: qp-cascade: the regularisation ``alpha`` of the cost ``-sigma + alpha/2 (|x|^2 + sigma^2)``
#: in unit size (methods/qp/cascade.py, cascade_form). The linear ``sigma`` is an exact
#: penalty: the level's largest scale is kept exactly while ``alpha (phi' + sigma) < 1``,
#: ``phi`` half the squared length of the shortest command as a function of ``sigma``;
#: ``alpha`` is large enough for the backends, asked for a duality gap of QP_EPS_ABS, to
#: choose the shortest command to about ``sqrt(QP_EPS_ABS / alpha)`` of the box.
CASCADE_ALPHA = 1e-5

#: Regularisation of the exact cascade's first stage, ``min -sigma + eps/2 |(x, sigma)|^2`` in
#: unit size (a QP every backend accepts, quadprog included), and of ``sigma`` in its second stage.
EXACT_REGULARIZATION = 1e-10

#: The exact cascade's certificate: a level's scale is certified when the largest scale
#: bounded by LP duality exceeds the scale of a verified command by at most
#: CERTIFIED_SCALE_GAP; a command is verified when it satisfies the level's constraints to
#: CERTIFIED_FEASIBILITY (relative to ``max(1, |data|)``), and an infeasible level is certified
#: by a Farkas bound positive with a relative margin CERTIFIED_FEASIBILITY.
CERTIFIED_SCALE_GAP = 1e-7
CERTIFIED_FEASIBILITY = 1e-8

#: qp-lexls: ``min 1/2 (|w_k|^2 + LEXLS_REGULARIZATION |x|^2)`` in unit size, the damping
#: that makes each level's QP strictly convex and picks the smallest command on the last one.
#: It trades task error along a direction of singular value ``sigma`` by ``eps / (sigma^2 +
#: eps)``. The rule: below the square of the smallest singular value the hard set keeps in
#: unit size (8e-6, above QP_RANK_RTOL), so that the ``first level`` clause holds, and large
#: enough for quadprog's Hessian ``diag(eps I, I)`` (docs/results/qp-sets.md).
LEXLS_REGULARIZATION = 1e-12

#: qp-weighted: the default ``damping`` of ``damping |x|^2`` in unit size, the weights
#: normalised to largest 1 (methods/qp/weighted.py; docs/methods.md, *qp-weighted*). The
#: rule: the smallest at which the exact active sets give one command (quadprog and daqp within
#: 3e-9 of each other, relative to ``1 + |qdd|``, on the default sets; quadprog within 2e-10 of
#: scipy's lsq_linear on the tests' 1,000 problems);
#: at pink's 1e-12 the directions the tasks hardly see (the hard set's) are left to round-off.
WEIGHTED_DAMPING = 1e-6

#: daqp-hier: DAQP's ``rho_soft``, the weight of the command ``|x|^2`` against the soft rows'
#: violation in its hierarchical least squares; it trades task error along a direction of
#: singular value ``sigma`` of the normalised rows by ``rho / (sigma^2 + rho)``. The rule:
#: small enough for the ``first level`` clause on the hard set (DAQP's default 1e-6 is not),
#: and no smaller, where DAQP fails problems and breaks priority (docs/results/qp-sets.md).
DAQP_SOFT_WEIGHT = 1e-9


# --------------------------------------------------------------------------- closed loop
# The acceptance thresholds of the closed-loop runs of Sect. VII (docs/closed_loop.md).

#: A run holds the joint limits when ``max_bound_violation`` (the largest excess of the
#: joint range [rad], velocity [rad/s] or acceleration [rad/s^2] limits its commands ask
#: for, simulation.limit_violation) is at most this.
LIMIT_VIOLATION_TOL = 1e-9

#: A run's T_tot reproduces the paper's when within this fraction of Table I's.
T_TOT_RTOL = 0.2

#: S4 keeps the elbow in the (X, Z) plane when its mean ``|x2|`` is below this [m].
ELBOW_PLANE_TOL = 1e-3


# --------------------------------------------------------------------------- promises
# The accuracy each method states when it registers (methods/registry.py, MethodInfo), the
# tol of its promises (docs/honesty.md).

#: The SNS family and the task-priority baselines: exact arithmetic up to round-off.
SNS_ACCURACY = 1e-9

#: The QP methods: the accuracy their backends are asked for is QP_EPS_ABS; what a
#: level's equality keeps after presolve and freezing is stated at this.
QP_ACCURACY = 1e-6
