"""The closed-loop runs of Sect. VII (S1-S4) and Sect. VIII (E1, E2) on the KUKA LWR IV.

A :class:`Scenario` fixes the task stack, the path of the end effector and the box the
controller is given; the method that drives it is a parameter of
:func:`~sns_vs_qp.closed_loop.simulation.run_scenario` (each scenario names the paper's as
default). Every constant of the paper and every choice it leaves open is a field of
:class:`Settings`, with the reason for the choice, and nowhere else.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ..bounds import SMALLEST
from ..errors import ProblemError
from ..values import check_kinds

DEG = np.pi / 180.0


@dataclass(frozen=True)
class Settings:
    """The paper's settings (Sect. VII-VIII) and the choices it leaves open.

    The entries from ``T`` to ``q_preferred`` below are the paper's numbers (``A_max`` is
    the robot's, not a field); those after them, the choices the paper leaves open.

    Attributes
    ----------
    T : sampling time [s], also the T of the box shaping (eqs. 5-7).
    k_P, k_D : gains of the hexagon's speed profile, eq. (15).
    k_d : self-motion damping gain, eq. (14).
    k_e : elbow gain, eq. (18).
    hexagon_centre, hexagon_radius : the circle the hexagon is inscribed in, (Y, Z) plane [m].
    A_max : the acceleration limits of the robot, ``robot.limits`` of
        :class:`~sns_vs_qp.robots.LWR4` (300 deg/s^2 for every joint), are the paper's.
    hexagon_laps : the hexagon is cycled twice.
    circle_centre, circle_radius, circle_points : Experiment 1's 20 points [m].
    triangle_points : Experiment 2's 3 points, on the same circle.
    V : Experiment 1-2 speed [m/s].
    alpha_beta, alpha_plus_beta : eq. (13)'s gains, ``alpha beta = 0.5``, ``alpha + beta = 10``.
    q_preferred : Sect. VIII's preferred configuration q0 of ``H(q) = -|q - q0|^2 / 2`` [rad].
    first_angle, turn : vertex order. The first point is at angle ``first_angle`` in the
        (Y, Z) plane, ``x = centre + radius (0, cos a, sin a)`` (90 deg: the top vertex), the
        next ones ``turn * 360/points`` deg further (-1: clockwise seen from +X, i.e. the
        top vertex, then towards +Y), the order of docs/lwr.md.
    epsilon : vertex tolerance [m]: the target switches to the next point at the first
        sample where ``|x_r - f_1(q)| < epsilon``. 3 cm, because with the model of
        :mod:`~sns_vs_qp.robots.lwr4` the lower-left vertex ``C + (0, -0.1732, -0.1)`` is
        out of reach: it is 0.294 m from the shoulder (joint 2), and within the joint ranges
        the flange comes no closer than 0.317 m to it; a tolerance under 2.3 cm would make
        the hexagon impossible to complete by any controller.
    closing : the path ends when the points have been visited ``laps`` times
        (``laps * points`` targets after the first leg, the last being the point before the
        first: False, "to go twice through the six desired Cartesian points") or back at
        the first point (one more target: True).
    experiment_laps : the experiments go once through their points.
    hexagon_shift : ``(DY, DZ)`` added to ``hexagon_centre`` [m]; (0, 0) is the paper's
        placement, a shift brings the vertex the model cannot reach into its workspace
        (docs/closed_loop.md, the study).
    a_max_factor : the robot's acceleration limits ``A_min, A_max`` are multiplied by this
        in the run (1: the paper's 300 deg/s^2; ``180 / pi``: 300 *rad*/s^2), a stronger arm
        for a controller that follows eq. (15) (docs/closed_loop.md, the study).
    max_time : stopping rule: a run ends when its last point is reached or at this time,
        1.5 times the longest T_tot of Table I (5.286 s), whichever comes first; a run stopped by it is not finished
        (T_tot NaN, ``finished = False``) [s].

    Notes
    -----
    Fixed choices, not fields: the start ``f_1(q(0))`` is not on the hexagon, the end
    effector first goes to the first vertex with the same law (15)-(16), and T_tot counts
    that leg (T_tot is the time from ``t = 0`` until the last point is reached). Eqs.
    (15)-(16) write ``J_1(q_{h-1}) qdot_{h-1}``, eq. (19) ``J_2(q_h) qdot_h``: the velocity of
    the current sample is used in all three, the state ``(q_h, qdot_h)`` being known exactly
    in simulation (with the sample before, eq. 16 at scale 1 is a deadbeat loop with a
    one-sample delay, whose poles lie on the unit circle). The experiments, whose q(0)
    Sect. VIII does not give, start at ``q_preferred``, the configuration their secondary
    task attracts to, and first approach the circle.
    """

    T: float = 1e-3
    k_P: float = 10.0
    k_D: float = 0.1
    k_d: float = 1000.0
    k_e: float = 50.0
    hexagon_centre: tuple[float, float, float] = (0.1, 0.35, 0.6235)
    hexagon_radius: float = 0.2
    hexagon_laps: int = 2
    circle_centre: tuple[float, float, float] = (-0.5, 0.0, 0.5)
    circle_radius: float = 0.3
    circle_points: int = 20
    triangle_points: int = 3
    V: float = 0.3
    alpha_beta: float = 0.5
    alpha_plus_beta: float = 10.0
    q_preferred: tuple[float, ...] = (0.0, 1.0472, 0.0, 1.5708, 0.0, 0.0, 0.0)
    first_angle: float = 90.0 * DEG
    turn: int = -1
    epsilon: float = 0.03
    closing: bool = False
    experiment_laps: int = 1
    hexagon_shift: tuple[float, float] = (0.0, 0.0)
    a_max_factor: float = 1.0
    max_time: float = 8.0

    def __post_init__(self) -> None:
        check_kinds(self, "Settings")  # each field of its default's kind, numbers finite and at most 1e12
        for name in ("hexagon_centre", "hexagon_shift", "circle_centre", "q_preferred"):
            value, default = getattr(self, name), getattr(Settings, name)
            if len(value) != len(default):
                raise ProblemError(f"Settings.{name}: expected {len(default)} numbers, got {len(value)}")
        for name in ("T", "k_P", "k_d", "k_e", "hexagon_radius", "circle_radius", "V",
                     "alpha_beta", "alpha_plus_beta", "epsilon", "a_max_factor", "max_time"):
            value = getattr(self, name)
            if not value > 0:
                raise ProblemError(f"Settings.{name}: must be positive, got {value}")
        if not SMALLEST <= self.T:
            raise ProblemError(f"Settings.T: must be at least {SMALLEST:g} s (shape_bounds), got {self.T}")
        if self.k_D < 0:
            raise ProblemError(f"Settings.k_D: must be >= 0, got {self.k_D}")
        for name in ("hexagon_laps", "circle_points", "triangle_points", "experiment_laps"):
            if getattr(self, name) < 1:
                raise ProblemError(f"Settings.{name}: must be >= 1, got {getattr(self, name)}")
        if self.turn not in (-1, 1):
            raise ProblemError(f"Settings.turn: -1 (clockwise) or +1, got {self.turn}")


#: The settings of every run unless told otherwise: the paper's, as stated (preset ``paper``).
SETTINGS = Settings()

#: The nearest setting the model can follow (preset ``paper-calibrated``), found by
#: ``scripts/table_one_study.py`` (docs/closed_loop.md, "The study"): the smallest shift of the
#: hexagon that puts every vertex in reach with every joint 5 deg inside its range, then,
#: among the vertex tolerances and arm strengths where every scenario but S2 finishes, the
#: least-squares fit of log T_tot to Table I's: the hexagon 4 cm further along +Y and +Z,
#: epsilon = 1 cm, A_max = 300 rad/s^2 (the paper's 300 read in rad/s^2, 57.3 x).
CALIBRATED = Settings(hexagon_shift=(0.04, 0.04), epsilon=0.01, a_max_factor=180.0 / np.pi)

#: The presets of ``simulate --preset``, by name.
PRESETS: dict[str, Settings] = {"paper": SETTINGS, "paper-calibrated": CALIBRATED}


def preset(name: str) -> Settings:
    """The preset called ``name``, or a :class:`~sns_vs_qp.errors.ProblemError` listing them."""
    try:
        return PRESETS[name]
    except KeyError:
        raise ProblemError(f"preset: unknown preset {name!r}; one of {', '.join(PRESETS)}") from None


def differences(settings: Settings, reference: Settings = SETTINGS) -> dict:
    """The fields of ``settings`` that differ from ``reference`` (the paper's), by name."""
    return {f.name: getattr(settings, f.name) for f in fields(Settings)
            if getattr(settings, f.name) != getattr(reference, f.name)}


def describe_differences(settings: Settings, reference: Settings = SETTINGS) -> str:
    """:func:`differences` as one line, e.g. ``"hexagon_shift 0.04 0.04, epsilon 0.01,
    a_max_factor 57.3"``; ``"as stated"`` when there are none."""
    def text(value) -> str:
        return " ".join(f"{v:.4g}" for v in value) if isinstance(value, tuple) else f"{value:.4g}"

    changed = differences(settings, reference)
    return ", ".join(f"{key} {text(value)}" for key, value in changed.items()) if changed else "as stated"


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run of the paper.

    Attributes
    ----------
    name : ``S1`` ... ``E2``.
    title : what it is, in the paper's words.
    path : ``"hexagon"`` (Sect. VII, speed of eq. 15), ``"circle"`` (Experiment 1) or
        ``"triangle"`` (Experiment 2), both at the constant speed V.
    secondary : the tasks below the end-effector position, in priority order:
        ``"elbow-y"`` (eqs. 18-19), ``"damping"`` (eq. 14), ``"gradient"`` (eq. 13).
    box : the box the controller is given: ``"acceleration"`` (only ``+-A_max``, S1 and
        S3, "only the limits +-A_max on joint acceleration have been considered") or
        ``"full"`` (eq. 7: joint range, velocity and acceleration, eqs. 4-6).
    method : the paper's method, the default controller (tp-scaled = pseudoinverse or
        task priority with standard task scaling).
    paper : Table I's row ``(T_tot [s], mean e_d [rad], mean |xdot_el| [m/s], mean |x2| [m])``
        or None.
    """

    name: str
    title: str
    path: str
    secondary: tuple[str, ...]
    box: str
    method: str
    paper: tuple[float, float, float, float] | None = None


#: Table I's columns, in its order, as named in the run summary.
TABLE_I_COLUMNS = ("T_tot", "mean_direction_error", "mean_elbow_speed", "mean_abs_x2")

#: The scenarios by name: S1-S4 (with S2-damp, S2 with the damping of eq. 14) and E1, E2.
SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("S1", "pseudoinverse + standard task scaling, +-A_max only", "hexagon", (), "acceleration",
                 "tp-scaled", (4.972, 0.0769, 0.2764, 0.0348)),
        Scenario("S2", "SNS, full box (4)", "hexagon", (), "full", "sns", (4.917, 0.0157, 0.3287, 0.1430)),
        Scenario("S2-damp", "SNS + self-motion damping (14)", "hexagon", ("damping",), "full", "sns",
                 (4.740, 0.0066, 0.2513, 0.0445)),
        Scenario("S3", "task priority + standard task scaling, end effector + elbow, +-A_max only", "hexagon",
                 ("elbow-y",), "acceleration", "tp-scaled", (5.286, 0.1376, 0.3121, 0.0045)),
        Scenario("S4", "SNS, end effector + elbow", "hexagon", ("elbow-y",), "full", "sns",
                 (5.018, 0.0138, 8.8e-4, 2.6e-5)),
        Scenario("E1", "Experiment 1: 20 points on a circle at V, projected gradient", "circle", ("gradient",),
                 "full", "sns"),
        Scenario("E2", "Experiment 2: 3 points at V, projected gradient", "triangle", ("gradient",), "full", "sns"),
    )
}


def scenario(name: str) -> Scenario:
    """The scenario called ``name``, or a :class:`~sns_vs_qp.errors.ProblemError` listing them."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ProblemError(f"unknown scenario {name!r}; one of {', '.join(SCENARIOS)}") from None


def waypoints(path: str, settings: Settings = SETTINGS) -> np.ndarray:
    """The end effector's targets ``x_r`` of ``path``, in the order they are visited, (k, 3) [m].

    The points lie on a circle in the (Y, Z) plane, ``centre + radius (0, cos a, sin a)``,
    from ``settings.first_angle`` in steps of ``settings.turn * 2 pi / points``, repeated
    for each lap (:class:`Settings`: ``closing`` adds the first point at the end); the
    hexagon's centre is ``hexagon_centre`` moved by ``hexagon_shift``.
    """
    if path == "hexagon":
        centre = np.asarray(settings.hexagon_centre) + np.array([0.0, *settings.hexagon_shift])
        radius, points, laps = settings.hexagon_radius, 6, settings.hexagon_laps
    elif path in ("circle", "triangle"):
        points = settings.circle_points if path == "circle" else settings.triangle_points
        centre, radius, laps = settings.circle_centre, settings.circle_radius, settings.experiment_laps
    else:
        raise ProblemError(f"path: unknown path {path!r}; one of hexagon, circle, triangle")
    count = laps * points + int(settings.closing)
    angles = settings.first_angle + settings.turn * 2.0 * np.pi * np.arange(count) / points
    offsets = np.column_stack([np.zeros(count), np.cos(angles), np.sin(angles)])
    return np.asarray(centre) + radius * offsets
