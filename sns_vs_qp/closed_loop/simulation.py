"""Closed-loop runs on the KUKA LWR IV at T = 1 ms (Sect. VII-VIII), :func:`run_scenario`.

At each sample ``t_h = h T``, with the state ``(q_h, qdot_h)``:

1. the robot model is evaluated once (:class:`RobotAtSample`, one Pinocchio pass);
2. the target ``x_r`` switches to the next point when it is reached within epsilon;
3. the tasks: the end-effector position (eqs. 15-16), then the elbow y (eqs. 18-19), the
   self-motion damping (eq. 14) or the projected gradient (eq. 13); the box is shaped
   (eqs. 5-7) or is only ``+-A_max``; the method's :class:`~sns_vs_qp.methods.solver.Solver` solves them;
4. the hardware clips the command to the box of eq. (7) (with ``torque_box``, it also
   saturates the torque ``M qdd + n`` at ``T_max``) and holds it for T:
   ``q += qdot T + qdd T^2 / 2``, ``qdot += qdd T``, the double integrator of eqs. (5)-(7).

The choices the paper leaves open are the fields of
:class:`~sns_vs_qp.closed_loop.scenarios.Settings` (docs/closed_loop.md).
"""

from __future__ import annotations

import math
import operator
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd
import pinocchio as pin

from ..benchmark.environment import time_pinv
from ..bounds import shape_bounds
from ..errors import MethodError, ProblemError
from ..methods import method_names
from ..methods.solver import Solver
from ..metrics import angle
from ..problem import Problem, Task
from ..robots import ELBOW_Y, LWR4, POSITION, state_box
from ..robots.lwr4 import Q0
from ..robots.robot import stronger_robot
from ..robots.state import damping_acceleration, row_index
from ..solution import NO_COMMAND
from ..tolerances import JOINT_RANGE_ATOL, box_slack
from .scenarios import SETTINGS, Scenario, Settings, scenario, waypoints

#: The frames the scenarios use: the end effector (primary task) and the elbow.
FRAMES = ("ee", "elbow")
#: Torque boxes of the torque-limited variant (:func:`~sns_vs_qp.robots.state_box`).
TORQUE_BOXES = ("torque-paper", "torque-guaranteed")


class FrameAtSample:
    """One frame of :class:`RobotAtSample` at its current state: ``position`` of its origin
    (3,) [m], Jacobian ``J`` (6, n) of eq. (1) (``LOCAL_WORLD_ALIGNED``), linear ``velocity``
    ``J[:3] qdot`` (3,) [m/s] and ``drift`` ``Jdot qdot`` (6,), its classical acceleration at
    ``qdd = 0``; ``id`` is the frame's index in the model."""

    __slots__ = ("id", "position", "J", "velocity", "drift")

    def __init__(self, frame_id: int) -> None:
        self.id = frame_id
        self.position = self.J = self.velocity = self.drift = None


class RobotAtSample:
    """The robot at the current sample: the end effector's and the elbow's position,
    Jacobian (eq. 1, ``LOCAL_WORLD_ALIGNED``), velocity and drift ``Jdot qdot`` from one
    Pinocchio pass, behind the robot interface of :func:`~sns_vs_qp.robots.frame_task` and
    :func:`~sns_vs_qp.robots.robot_problem`.

    :meth:`update` evaluates the model at ``(q, qdot)`` into ``frames`` (a
    :class:`FrameAtSample` per name of :data:`FRAMES`, the same objects from sample to
    sample); the other methods answer for that very state only (the same array objects), and
    raise otherwise.
    """

    def __init__(self, robot) -> None:
        self.robot = robot
        self.limits = robot.limits
        self.torque_limits = robot.torque_limits
        self._model = robot.model
        self._data = robot.model.createData()
        self.frames = {frame: FrameAtSample(robot.model.getFrameId(frame)) for frame in FRAMES}
        self._each = tuple(self.frames.values())
        self._zero = np.zeros(robot.n)
        self.q = self.qdot = None

    def update(self, q: np.ndarray, qdot: np.ndarray) -> None:
        """Evaluate the kinematics of :data:`FRAMES` at ``(q, qdot)`` (zero acceleration):
        one ``forwardKinematics`` (placements, velocities, accelerations) and one
        ``computeJointJacobians`` for the whole robot, then per frame its placement, its
        Jacobian, its linear velocity ``J[:3] qdot`` and its classical acceleration (the drift)."""
        model, data, world = self._model, self._data, pin.LOCAL_WORLD_ALIGNED
        pin.forwardKinematics(model, data, q, qdot, self._zero)
        pin.computeJointJacobians(model, data)
        self.q, self.qdot = q, qdot
        for frame in self._each:
            fid = frame.id
            frame.position = pin.updateFramePlacement(model, data, fid).translation.copy()
            J = frame.J = pin.getFrameJacobian(model, data, fid, world)
            frame.velocity = J[:3].dot(qdot)
            frame.drift = pin.getFrameClassicalAcceleration(model, data, fid, world).vector

    def _frame(self, q, frame: str) -> FrameAtSample:
        """The frame ``frame`` at the state ``q`` (ProblemError at another state or frame)."""
        if q is not self.q:
            raise ProblemError("RobotAtSample: asked at another state than the one of update()")
        at = self.frames.get(frame)
        if at is None:
            raise ProblemError(f"frame: {frame!r} is not evaluated per sample; one of {', '.join(FRAMES)}")
        return at

    def position(self, q, frame: str = "ee") -> np.ndarray:
        """Position of ``frame``'s origin, (3,) [m]."""
        return self._frame(q, frame).position

    def jacobian(self, q, frame: str = "ee") -> np.ndarray:
        """Jacobian of ``frame``, (6, n), as :meth:`Robot.jacobian <sns_vs_qp.robots.robot.Robot.jacobian>`."""
        return self._frame(q, frame).J

    def drift(self, q, qdot, frame: str = "ee") -> np.ndarray:
        """``Jdot qdot`` of ``frame``, (6,), as :meth:`Robot.drift <sns_vs_qp.robots.robot.Robot.drift>`."""
        at = self._frame(q, frame)
        if qdot is not self.qdot:
            raise ProblemError("RobotAtSample: asked at another velocity than the one of update()")
        return at.drift

    def mass_matrix(self, q) -> np.ndarray:
        """``M(q)`` of the robot (for the torque boxes)."""
        return self.robot.mass_matrix(q)

    def nonlinear_effects(self, q, qdot) -> np.ndarray:
        """``n(q, qdot)`` of the robot (for the torque boxes)."""
        return self.robot.nonlinear_effects(q, qdot)


def _norm(x: np.ndarray) -> float:
    """``np.linalg.norm(x)`` of a 1-d float array, the same number (``sqrt(x . x)``), with
    one numpy call."""
    return math.sqrt(x.dot(x))


def gradient_acceleration(q, qdot, q_preferred, alpha_beta: float, alpha_plus_beta: float) -> np.ndarray:
    """The projected-gradient configuration-space task of eq. (13) for Sect. VIII's
    ``H(q) = -(q - q0)^T (q - q0) / 2``, (n,): with ``grad H = -(q - q0)`` and ``hess H = -I``,
    ``qdd_CS = alpha hess H qdot + beta (alpha grad H - qdot)`` is
    ``qdd_CS = -(alpha + beta) qdot - alpha beta (q - q0)``."""
    return -alpha_plus_beta * qdot - alpha_beta * (q - q_preferred)


def path_direction_error(direction: np.ndarray, velocity: np.ndarray) -> np.ndarray:
    """Eq. (17) per sample: the :func:`~sns_vs_qp.metrics.angle` between the desired direction
    ``x_r - f_1(q)`` and the velocity ``J_1(q) qdot`` [rad]; NaN where the end effector is at rest.

    ``direction`` and ``velocity`` are (k, 3); returns (k,).
    """
    return angle(direction, velocity)


def limit_violation(limits, q, qdot, qdd, T: float) -> np.ndarray:
    """How far the command ``qdd`` held for T takes the robot beyond its limits (eq. 4):
    the largest of the joint-range excess of ``q + qdot T + qdd T^2/2`` [rad], the velocity
    excess of ``qdot + qdd T`` [rad/s] and the acceleration excess of ``qdd`` [rad/s^2];
    0 when every limit holds. A command inside the box of eq. (7) has none.

    ``q``, ``qdot``, ``qdd`` are (k, n); returns (k,).
    """
    q_next = q + qdot * T + 0.5 * qdd * T**2
    qdot_next = qdot + qdd * T
    excess = np.maximum.reduce([
        q_next - limits.q_max, limits.q_min - q_next, np.abs(qdot_next) - limits.v_max,
        qdd - limits.a_max, limits.a_min - qdd, np.zeros_like(qdd),
    ])
    return excess.max(axis=1)


@dataclass
class SimulationResult:
    """One closed-loop run.

    Attributes
    ----------
    scenario : the :class:`~sns_vs_qp.closed_loop.scenarios.Scenario`.
    method : the controller (registered method name).
    options : the method's options.
    settings : the :class:`~sns_vs_qp.closed_loop.scenarios.Settings` of the run.
    targets : (k, 3) the points ``x_r`` in the order visited [m].
    trajectory : one row per sample: time ``t`` [s], ``target`` (index into ``targets``),
        ``e_d`` (eq. 17) [rad], ``ee_speed`` and ``V_h`` (the desired speed, eq. 15) [m/s],
        ``scale_k`` per level, ``ee_x..z`` and ``elbow_x..z`` [m], ``elbow_speed``
        ``|xdot_el|`` [m/s], ``q1..``, ``qdot1..``, ``qdd1..`` (the applied command),
        ``status``, ``solve_time`` [s], ``violation`` (:func:`limit_violation` of the
        method's command), ``clipped`` (the hardware changed the command) and ``stopped``
        (a joint ran into its range limit).
    summary : :func:`summarise`'s dictionary.
    """

    scenario: Scenario
    method: str
    options: dict
    settings: Settings
    targets: np.ndarray
    trajectory: pd.DataFrame
    summary: dict


def _stack(rows, width: int) -> np.ndarray:
    """The logged rows of one quantity (a sequence of them) as a (k, width) array."""
    return np.array(rows, dtype=float).reshape(len(rows), width)


def _add_secondary_levels(kinds, at: RobotAtSample, q, qdot, settings: Settings, q_preferred: np.ndarray,
                          J: list, xdd: list, drift: list) -> None:
    """Append the levels of the secondary tasks ``kinds`` to ``J``, ``xdd`` and ``drift`` as
    :func:`_sample_levels` gives them: the elbow y (eqs. 18-19, row ``ELBOW_Y`` of the elbow),
    the self-motion damping (eq. 14) or the projected gradient towards ``q_preferred`` (eq. 13),
    the last two configuration-space tasks."""
    for kind in kinds:
        if kind == "elbow-y":
            elbow = at.frames["elbow"]
            xdot2 = -settings.k_e * elbow.position.item(1)  # eq. (18)
            J.append(elbow.J[_ELBOW_Y])
            xdd.append(np.array([(xdot2 - elbow.velocity.item(1)) / settings.T]))  # eq. (19)
            drift.append(elbow.drift[_ELBOW_Y])
            continue
        if kind == "damping":
            xdd.append(damping_acceleration(qdot, settings.k_d))  # eq. (14)
        elif kind == "gradient":
            xdd.append(gradient_acceleration(q, qdot, q_preferred, settings.alpha_beta,
                                             settings.alpha_plus_beta))  # eq. (13)
        else:
            raise ProblemError(f"secondary task: unknown kind {kind!r}; one of elbow-y, damping, gradient")
        J.append(None)
        drift.append(None)


#: The rows of the end effector's task (its position) and of the elbow's (its y), as indices:
#: the loop reads them from the frames :meth:`RobotAtSample.update` evaluated (the views
#: :func:`~sns_vs_qp.robots.state.frame_rows` gives, without its checks in each sample).
_POSITION, _ELBOW_Y = row_index(POSITION), row_index(ELBOW_Y)

#: The quantities a run logs, in the order of a sample's entries in the log (stacked after the loop).
LOGGED = ("direction", "ee", "ee_velocity", "elbow", "elbow_velocity", "q", "qdot", "command", "clipped_command",
          "qdd", "V_h", "solve_time", "target", "status", "scales")


def run_scenario(
    name: str,
    method: str | None = None,
    *,
    settings: Settings = SETTINGS,
    torque_box: str | None = None,
    robot: LWR4 | None = None,
    **options,
) -> SimulationResult:
    """Run scenario ``name`` (``S1`` ... ``E2``) in closed loop with ``method`` as controller.

    Parameters
    ----------
    name : a key of :data:`~sns_vs_qp.closed_loop.scenarios.SCENARIOS`.
    method : any registered method; default the scenario's (the paper's).
    settings : the paper's constants and the open choices.
    torque_box : None for the kinematic model of Sect. VII; ``"torque-paper"`` or
        ``"torque-guaranteed"`` for the torque-limited variant: the robot saturates
        ``|M(q) qdd + n(q, qdot)| <= T_max`` and a full-box scenario gives the method that
        box (Sect. IV-A, through :func:`~sns_vs_qp.robots.state_box`).
    robot : the LWR IV model (a new one when None); its acceleration limits are multiplied
        by ``settings.a_max_factor`` for the run.
    **options : passed to the method (e.g. ``backend="daqp"``). A method that takes
        ``warm_start`` is warm-started by its Solver from the last answer with a command, unless
        given one (a warm call without a command is made again cold).

    Returns
    -------
    SimulationResult

    Notes
    -----
    The hardware applies ``clip(qdd, box of eq. 7)`` (eqs. 4-7 with the robot's limits) and
    stops a joint at its range limit (position clamped, velocity into the limit zeroed).
    Along a run whose commands stay in the box of :func:`~sns_vs_qp.bounds.shape_bounds`
    every state is viable (the joints can brake to rest inside their ranges, in discrete
    time), so the box is never empty and neither safeguard acts; they are there for the
    methods that leave the box (``S1``, ``S3``: ``+-A_max`` only) and the torque-limited
    robot. ``max_bound_violation`` measures the commands, before the hardware.
    """
    spec, method = _checked(name, method, torque_box)
    robot = stronger_robot(robot or LWR4(), settings.a_max_factor)
    targets = waypoints(spec.path, settings)
    log, stopped, k, finished, wall = _closed_loop(spec, method, options, settings, torque_box, robot, targets)
    yardstick = time_pinv()  # the host's speed right after the loop
    trajectory = _trajectory(log, stopped, k, 1 + len(spec.secondary), robot.limits, settings.T)
    options = {key: value for key, value in options.items() if key != "warm_start" or value is None}
    summary = summarise(trajectory, spec, method, finished, settings.T, wall, yardstick)
    return SimulationResult(spec, method, options, settings, targets, trajectory, summary)


def _checked(name: str, method: str | None, torque_box: str | None) -> tuple[Scenario, str]:
    """The scenario ``name`` and the controller (``method``, or the scenario's), checked with
    ``torque_box``: a MethodError or ProblemError names what is unknown."""
    spec = scenario(name)
    method = method or spec.method
    if method not in method_names():
        raise MethodError(f"unknown method {method!r}; registered methods: {', '.join(method_names())}")
    if torque_box is not None and torque_box not in TORQUE_BOXES:
        raise ProblemError(f"torque_box: {torque_box!r} is not one of {', '.join(TORQUE_BOXES)} (or None)")
    return spec, method


def _closed_loop(spec: Scenario, method: str, options: dict, settings: Settings, torque_box: str | None,
                 robot: LWR4, targets: np.ndarray) -> tuple[list, np.ndarray, int, bool, float]:
    """The samples of one run (module docstring): ``(log, stopped, k, finished, wall)``, the
    :data:`LOGGED` quantities of each sample in turn, in one list, which samples a joint stopped at its
    range limit, the number of samples ``k``, whether the last point was reached, and the wall
    time of the samples after the first [s]. The method is a
    :class:`~sns_vs_qp.methods.solver.Solver` made at the first sample (the stack's shape never
    changes), which warm-starts a method with a ``warm_start`` option from its last answer
    with a command (docs/qp.md, *Warm starts*)."""
    at = RobotAtSample(robot)
    ee, elbow = at.frames["ee"], at.frames["elbow"]
    limits, T = robot.limits, settings.T
    points = list(targets)  # the rows, as arrays
    constant_speed = spec.path != "hexagon"
    steps = int(round(settings.max_time / T))
    log: list = []
    stopped = np.zeros(steps, dtype=bool)
    q = (np.asarray(settings.q_preferred, dtype=float) if constant_speed else Q0).copy()
    qdot = np.zeros(robot.n)
    r, finished, h = 0, False, 0
    solver = None
    # Per-run constants of the loop (the same numbers the formulas would give each sample).
    q_high, q_low = (limits.q_max + JOINT_RANGE_ATOL).tolist(), (limits.q_min - JOINT_RANGE_ATOL).tolist()
    q_preferred = np.asarray(settings.q_preferred)
    start = time.perf_counter()
    for h in range(steps):
        at.update(q, qdot)
        x = ee.position
        r, e, d, finished = _next_target(points, r, x, settings.epsilon)
        if finished:
            break
        J, xdd, drift, V_h = _sample_levels(spec, at, q, qdot, e, d, settings, constant_speed, q_preferred)
        hw_lower, hw_upper = shape_bounds(q, qdot, limits, T)  # the robot's limits, eq. (7)
        lower, upper = _method_box(spec, at, q, qdot, torque_box, T, hw_lower, hw_upper)
        if solver is None:
            solver = Solver(method, robot.n, [len(level) for level in xdd],
                            configuration_space=[k for k, J_k in enumerate(J) if J_k is None], **options)
        solution = solver.solve(J, xdd, lower, upper, drift)
        command = solution.qdd.copy()  # the method's array may be its own
        clipped_command, qdd = _hardware(robot, q, qdot, command, hw_lower, hw_upper, torque_box)
        log.extend((e, x, ee.velocity, elbow.position, elbow.velocity, q, qdot, command, clipped_command, qdd, V_h,
                    solution.solve_time, r, solution.status, solution.scales.copy()))
        q, qdot, stopped[h] = _held(q, qdot, qdd, T, q_high, q_low, limits)
        if h == 0:  # the first sample, where a method may compile or start a worker, is not timed
            start = time.perf_counter()
    else:
        h = steps
    return log, stopped, h, finished, time.perf_counter() - start


def _sample_levels(spec: Scenario, at: RobotAtSample, q, qdot, e: np.ndarray, d: float, settings: Settings,
                   constant_speed: bool, q_preferred: np.ndarray) -> tuple[list, list, list, float]:
    """The stack of a sample (module docstring, step 3) as :meth:`Solver.solve
    <sns_vs_qp.methods.solver.Solver.solve>` takes it, ``(J, xdd, drift, V_h)``: per level its
    ``J`` (None for a configuration-space task), ``xdd`` and ``drift`` (None: zero), and the
    desired speed ``V_h``. The end effector goes towards ``e = x_r - f_1(q)``, ``d = |e|``, at
    ``V`` (``constant_speed``) or at ``V_h`` of eq. (15), ``xdd_1`` of eq. (16); then the
    scenario's secondary tasks (:func:`_add_secondary_levels`)."""
    ee = at.frames["ee"]
    v = ee.velocity
    V_h = settings.V if constant_speed else settings.k_P * d - settings.k_D * _norm(v)  # eq. (15)
    T = settings.T
    xdd1 = np.array([(V_h * e_i / d - v_i) / T for e_i, v_i in zip(e.tolist(), v.tolist())])  # eq. (16), per row
    J, xdd, drift = [ee.J[_POSITION]], [xdd1], [ee.drift[_POSITION]]
    _add_secondary_levels(spec.secondary, at, q, qdot, settings, q_preferred, J, xdd, drift)
    return J, xdd, drift, V_h


def sample_problems(result: SimulationResult, *, torque_box: str | None = None,
                    robot: LWR4 | None = None) -> list[Problem]:
    """The problems the controller of ``result`` was given at its samples, in order (consecutive
    states of one trajectory), rebuilt from the trajectory's ``q``, ``qdot`` and ``target``.

    Parameters
    ----------
    result : a run of :func:`run_scenario`.
    torque_box, robot : those of the run (:func:`run_scenario`).

    Returns
    -------
    list of Problem
        One per sample: the tasks and the box the method solved there (the same numbers).
    """
    spec, settings = result.scenario, result.settings
    at = RobotAtSample(stronger_robot(robot or LWR4(), settings.a_max_factor))
    trajectory, n, T = result.trajectory, at.robot.n, settings.T
    states = (trajectory[[f"{label}{i + 1}" for i in range(n)]].to_numpy() for label in ("q", "qdot"))
    names, q_preferred = ("ee", *spec.secondary), np.asarray(settings.q_preferred)
    problems = []
    for q, qdot, r in zip(*states, trajectory["target"]):
        q, qdot = np.array(q), np.array(qdot)
        at.update(q, qdot)
        e = result.targets[r] - at.position(q, "ee")
        J, xdd, drift, _ = _sample_levels(spec, at, q, qdot, e, _norm(e), settings, spec.path != "hexagon",
                                          q_preferred)
        tasks = tuple(Task(np.eye(n) if J_k is None else J_k, xdd_k, drift_k, name)
                      for J_k, xdd_k, drift_k, name in zip(J, xdd, drift, names))
        box = _method_box(spec, at, q, qdot, torque_box, T, *shape_bounds(q, qdot, at.limits, T))
        problems.append(Problem(tasks, *box))
    return problems


def _next_target(points: list, r: int, x: np.ndarray, epsilon: float) -> tuple[int, np.ndarray, float, bool]:
    """The target at a sample: ``x_r`` switches to the next point when it is reached within
    ``epsilon``; ``(r, e, d, finished)`` with ``e = x_r - x``, ``d = |e|``, and ``finished``
    when the last point is reached."""
    e = points[r] - x
    d = _norm(e)
    while d < epsilon:  # x_r reached within epsilon: head to the next point
        r += 1
        if r == len(points):
            return r, e, d, True
        e = points[r] - x
        d = _norm(e)
    return r, e, d, False


def _method_box(spec: Scenario, at: RobotAtSample, q, qdot, torque_box: str | None, T: float, hw_lower: np.ndarray,
                hw_upper: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box the method is given: ``+-A_max`` only (S1, S3), the robot's own (eq. 7,
    ``hw_lower``, ``hw_upper``), or with ``torque_box`` that box of the torque-limited robot."""
    if spec.box == "acceleration":  # +-A_max only (S1, S3)
        return at.robot.limits.a_min, at.robot.limits.a_max
    if torque_box is None:
        return hw_lower, hw_upper
    return state_box(at, q, qdot, torque_box, T)


def _hardware(robot: LWR4, q, qdot, command: np.ndarray, hw_lower: np.ndarray, hw_upper: np.ndarray,
              torque_box: str | None) -> tuple[np.ndarray, np.ndarray]:
    """What the hardware applies: ``(clipped_command, qdd)``, the command clipped to the
    robot's box (eq. 7) and, with ``torque_box``, the acceleration of the torque
    ``M qdd + n`` saturated at ``T_max``."""
    # np.clip as numpy computes it (max, then min), in two calls
    qdd = clipped_command = np.minimum(np.maximum(command, hw_lower), hw_upper)
    if torque_box is not None:
        M, nle = robot.mass_matrix(q), robot.nonlinear_effects(q, qdot)
        tau = M @ qdd + nle
        if np.any(np.abs(tau) > robot.torque_limits):
            qdd = np.linalg.solve(M, np.clip(tau, -robot.torque_limits, robot.torque_limits) - nle)
    return clipped_command, qdd


def _held(q: np.ndarray, qdot: np.ndarray, qdd: np.ndarray, T: float, q_high: list, q_low: list,
          limits) -> tuple[np.ndarray, np.ndarray, bool]:
    """The command held for T (eqs. 5-7): ``(q, qdot)`` at the next sample, and whether a
    joint ran past ``q_high`` or ``q_low`` and was stopped at its range limit (position
    clamped, velocity zeroed): ``q + qdot T + 0.5 qdd T^2`` and ``qdot + qdd T``, joint by joint.
    """
    # in Python floats, joint by joint: the operations of numpy's arrays, in their order
    T2 = T**2
    velocities, accelerations = qdot.tolist(), qdd.tolist()
    q_next = [qi + vi * T + 0.5 * ai * T2 for qi, vi, ai in zip(q.tolist(), velocities, accelerations)]
    qdot_next = [vi + ai * T for vi, ai in zip(velocities, accelerations)]
    q, qdot = np.array(q_next), np.array(qdot_next)
    if not (any(map(operator.gt, q_next, q_high)) or any(map(operator.lt, q_next, q_low))):
        return q, qdot, False
    beyond = (q > q_high) | (q < q_low)
    return np.clip(q, limits.q_min, limits.q_max), np.where(beyond, 0.0, qdot), True


def _trajectory(entries: list, stopped: np.ndarray, k: int, levels: int, limits, T: float) -> pd.DataFrame:
    """The trajectory of :class:`SimulationResult` from the log ``entries`` of its ``k`` samples
    (:func:`_closed_loop`)."""
    n = len(limits.a_max)
    log = {key: entries[i::len(LOGGED)] for i, key in enumerate(LOGGED)}
    rows = {key: _stack(log[key], 3) for key in ("direction", "ee", "ee_velocity", "elbow", "elbow_velocity")}
    rows.update({key: _stack(log[key], n) for key in ("q", "qdot", "command", "clipped_command", "qdd")})
    command, box = rows["command"], rows["clipped_command"]
    # the hardware's clip to the box changed the command by more than the slack
    clipped = np.any(box != command, axis=1) & np.any(np.abs(box - command) > box_slack(command), axis=1)
    scales = _stack(log["scales"], levels)
    columns = {"t": np.arange(k) * T, "target": np.array(log["target"], dtype=int),
               "e_d": path_direction_error(rows["direction"], rows["ee_velocity"]),
               "ee_speed": np.linalg.norm(rows["ee_velocity"], axis=1), "V_h": np.array(log["V_h"], dtype=float),
               "elbow_speed": np.linalg.norm(rows["elbow_velocity"], axis=1)}
    columns.update({f"scale_{j + 1}": scales[:, j] for j in range(levels)})
    for frame in ("ee", "elbow"):
        columns.update({f"{frame}_{c}": rows[frame][:, i] for i, c in enumerate("xyz")})
    for label in ("q", "qdot", "qdd"):
        columns.update({f"{label}{i + 1}": rows[label][:, i] for i in range(n)})
    columns.update({
        "status": np.array(log["status"], dtype=object), "solve_time": np.array(log["solve_time"], dtype=float),
        "violation": limit_violation(limits, rows["q"], rows["qdot"], command, T),
        "clipped": clipped, "stopped": stopped[:k],
    })
    return pd.DataFrame(columns)


def summarise(trajectory: pd.DataFrame, spec: Scenario, method: str, finished: bool, T: float, wall: float,
              yardstick: float) -> dict:
    """The run's numbers: Table I's columns, the limits, the cost.

    Keys: ``scenario``, ``method``, ``steps``, ``finished``, ``T_tot`` (time from t = 0 to
    the last point, NaN when not finished) [s], ``mean_direction_error`` (mean e_d, eq. 17)
    [rad], ``mean_elbow_speed`` (mean ``|xdot_el|``) [m/s], ``mean_abs_x2`` (mean ``|y|`` of
    the elbow) [m], ``max_bound_violation`` (largest :func:`limit_violation` of the
    commands), ``clipped_steps`` (samples where the hardware changed the command),
    ``scaled_steps`` (primary task scale below 1), ``failed_steps``, solve time
    ``solve_time_median_us``, ``solve_time_p99_us``, ``solve_time_max_us``; the loop's
    ``wall_time_s``, the wall-clock time of its ``samples`` after the first (where a method
    may compile), ``real_time_factor``, their simulated time (``samples T``) over
    ``wall_time_s``, and ``pinv_per_sample``, the wall time of a sample over ``yardstick``,
    ``yardstick_us``.

    Parameters
    ----------
    trajectory : :class:`SimulationResult`'s, one row per sample.
    spec : the scenario.
    method : the controller.
    finished : whether the last point was reached.
    T : the sample time [s].
    wall : the wall-clock time of the samples after the first [s].
    yardstick : the ``pinv`` yardstick [s] (``benchmark.environment.time_pinv``).

    Returns
    -------
    dict
    """
    solve_us = trajectory["solve_time"].to_numpy() * 1e6
    steps = len(trajectory)
    samples = max(steps - 1, 0)
    return {
        "scenario": spec.name,
        "method": method,
        "steps": steps,
        "finished": finished,
        "T_tot": steps * T if finished else np.nan,
        "mean_direction_error": float(np.nanmean(trajectory["e_d"])),
        "mean_elbow_speed": float(trajectory["elbow_speed"].mean()),
        "mean_abs_x2": float(trajectory["elbow_y"].abs().mean()),
        "max_bound_violation": float(trajectory["violation"].max()),
        "clipped_steps": int(trajectory["clipped"].sum()),
        "stopped_steps": int(trajectory["stopped"].sum()),
        "scaled_steps": int((trajectory["scale_1"] < 1.0).sum()),
        "failed_steps": int(trajectory["status"].isin(NO_COMMAND).sum()),
        "solve_time_median_us": float(np.median(solve_us)),
        "solve_time_p99_us": float(np.percentile(solve_us, 99)),
        "solve_time_max_us": float(solve_us.max()),
        "wall_time_s": wall,
        "samples": samples,
        "real_time_factor": samples * T / wall if wall > 0 else np.nan,
        "pinv_per_sample": wall / samples / yardstick if samples > 0 else np.nan,
        "yardstick_us": yardstick * 1e6,
    }
