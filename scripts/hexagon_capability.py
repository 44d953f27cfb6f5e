"""What the LWR IV can do on the hexagon of Sect. VII, and what that allows T_tot to be.

    python scripts/hexagon_capability.py [--seed 0] [--restarts 12] [--per-side 8]

1. *Configurations on the path*: for ``per-side`` points on each of the six sides (and the
   vertices), damped least-squares IK of the flange position from ``restarts`` random
   configurations inside the joint ranges (the self-motion manifold is sampled, not one
   branch); the converged ones (1e-6 m) are kept.
2. *Capabilities there*, with the paper's limits (|qdd_i| <= 300 deg/s^2, |qdot_i| <= v_max,i):
   - ``a_side``: the largest acceleration along the side's direction u,
     ``max t s.t. J qdd = t u, |qdd| <= A`` (an LP, scipy's HiGHS), the drift left out;
   - ``a_any``: the largest ``|J qdd|`` in any direction, exact (a convex function's maximum
     over the box is at one of its 128 vertices);
   - ``v_any``: the largest end-effector speed ``|J qdot|``, likewise over the vertices of
     the velocity box.
3. *A lower bound on T_tot for any controller*: a point mass that starts at rest at
   ``f(q(0))`` and must pass through the 12 balls of radius epsilon around the targets in
   order, with ``|xdd| <= a_cap = max a_any`` and ``|xdot| <= v_cap = max v_any`` (the
   drift ``Jdot qdot`` left out): it must travel at least
   ``L = (|c_1 - x_0| - eps) + sum_k (|c_{k+1} - c_k| - 2 eps)``, and from rest that takes
   at least ``v_cap / a_cap + (L - v_cap^2 / (2 a_cap)) / v_cap`` (or ``sqrt(2 L / a_cap)``)
   -- turns at the vertices ignored, so the bound is loose.
4. *Eq. (15)-(16) on a point mass*: the same point mass driven by the paper's law,
   ``V = k_P d - k_D |v|``, ``xdd = (V e/d - v)/T``, scaled down as SNS scales a task (the
   direction kept) to ``|xdd| <= a`` and ``|v| <= v_cap``: T_tot and mean e_d (eq. 17) for
   a few isotropic capabilities ``a``, and the smallest ``a`` that finishes within Table I's
   T_tot (bisection). A real arm's capability is not isotropic and the drift costs some.
   Then T_tot of a point mass that follows the law closely, for a few vertex tolerances.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import replace

import numpy as np
from scipy.optimize import linprog

from sns_vs_qp.closed_loop.scenarios import SCENARIOS, SETTINGS, waypoints
from sns_vs_qp.robots import LWR4
from sns_vs_qp.robots.lwr4 import Q0

ROBOT = LWR4()
LIM = ROBOT.limits
SIGNS = np.array(list(itertools.product((-1.0, 1.0), repeat=7)))


def ik(point, q, iterations=200, damping=1e-3):
    """Damped least squares on the flange position, clipped to the joint ranges."""
    for _ in range(iterations):
        e = point - ROBOT.position(q)
        if np.linalg.norm(e) < 1e-6:
            return q
        J = ROBOT.jacobian(q)[:3]
        q = np.clip(q + J.T @ np.linalg.solve(J @ J.T + damping * np.eye(3), e), LIM.q_min, LIM.q_max)
    return None


def capabilities(q, u):
    J = ROBOT.jacobian(q)[:3]
    # max t : J qdd - t u = 0, -A <= qdd <= A; variables (qdd, t)
    res = linprog(np.r_[np.zeros(7), -1.0], A_eq=np.c_[J, -u], b_eq=np.zeros(3),
                  bounds=[(lo, hi) for lo, hi in zip(LIM.a_min, LIM.a_max)] + [(0, None)], method="highs")
    a_side = -res.fun if res.status == 0 else np.nan
    a_any = np.linalg.norm((SIGNS * LIM.a_max) @ J.T, axis=1).max()
    v_any = np.linalg.norm((SIGNS * LIM.v_max) @ J.T, axis=1).max()
    return a_side, a_any, v_any


def point_mass(a, v_cap, targets, x0, settings=SETTINGS, max_time=20.0):
    """Eqs. (15)-(16) on a point mass with direction-preserving scaling; (T_tot, mean e_d)."""
    T, x, v, r, errors = settings.T, x0.copy(), np.zeros(3), 0, []
    for h in range(int(max_time / T)):
        e = targets[r] - x
        d = np.linalg.norm(e)
        while d < settings.epsilon:
            r += 1
            if r == len(targets):
                return h * T, float(np.mean(errors))
            e = targets[r] - x
            d = np.linalg.norm(e)
        speed = np.linalg.norm(v)
        if speed > 0:
            errors.append(np.arccos(np.clip(e @ v / (d * speed), -1, 1)))
        xdd = ((settings.k_P * d - settings.k_D * speed) * e / d - v) / T
        s = min(1.0, a / np.linalg.norm(xdd))
        v_next = v + s * xdd * T
        if np.linalg.norm(v_next) > v_cap:  # the speed limit, by a smaller scale along xdd
            lo, hi = 0.0, s
            for _ in range(50):
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if np.linalg.norm(v + mid * xdd * T) <= v_cap else (lo, mid)
            s = lo
        x = x + v * T + 0.5 * s * xdd * T**2
        v = v + s * xdd * T
    return np.nan, float(np.mean(errors))


def _spread(x) -> str:
    return f"min {np.nanmin(x):.2f}, median {np.nanmedian(x):.2f}, max {np.nanmax(x):.2f}"


#: The isotropic capabilities [m/s^2] of the point mass beyond those measured on the arm, and
#: the vertex tolerances [m] of the point mass that follows the law closely.
POINT_MASS_CAPS, POINT_MASS_EPSILONS = (10.0, 20.0, 50.0, 100.0), (0.005, 0.01, 0.02, 0.03)


def hexagon_numbers(seed: int = 0, restarts: int = 12, per_side: int = 8) -> dict:
    """The measures of the module docstring. Keys: ``configurations`` (IK solutions kept);
    ``a_side``, ``a_any``, ``v_any`` (arrays over them); ``path_length`` L [m], ``a_cap``,
    ``v_cap`` and ``T_lower`` (the bound of step 3) [s]; ``point_mass`` (``(a, T_tot, e_d)``
    for the arm's median and largest ``a_side``, ``a_cap`` and :data:`POINT_MASS_CAPS`);
    ``a_for_paper`` (the smallest ``a`` finishing within Table I's S2 T_tot); ``close``
    (``(epsilon, T_tot, e_d)`` at ``|xdd| <= 1000`` for :data:`POINT_MASS_EPSILONS`)."""
    rng = np.random.default_rng(seed)
    corners = waypoints("hexagon")[:6]
    rows = []
    for k in range(6):
        start, end = corners[k], corners[(k + 1) % 6]
        u = (end - start) / np.linalg.norm(end - start)
        for f in np.linspace(0.0, 1.0, per_side, endpoint=False):
            for _ in range(restarts):
                q = ik(start + f * (end - start), rng.uniform(0.9 * LIM.q_min, 0.9 * LIM.q_max))
                if q is not None:
                    rows.append(capabilities(q, u))
    a_side, a_any, v_any = np.array(rows).T
    targets, x0, eps = waypoints("hexagon"), ROBOT.position(Q0), SETTINGS.epsilon
    L = np.linalg.norm(targets[0] - x0) - eps + sum(np.linalg.norm(np.diff(targets, axis=0), axis=1) - 2 * eps)
    a_cap, v_cap = np.nanmax(a_any), np.nanmax(v_any)
    t_lb = (v_cap / a_cap + (L - v_cap**2 / (2 * a_cap)) / v_cap) if L > v_cap**2 / (2 * a_cap) \
        else np.sqrt(2 * L / a_cap)
    caps = (np.nanmedian(a_side), np.nanmax(a_side), a_cap, *POINT_MASS_CAPS)
    paper = SCENARIOS["S2"].paper[0]
    lo, hi = 0.5, 500.0
    for _ in range(25):
        mid = np.sqrt(lo * hi)
        t, _ = point_mass(mid, v_cap, targets, x0)
        lo, hi = (lo, mid) if t <= paper else (mid, hi)
    close = [(e, *point_mass(1000.0, v_cap, targets, x0, replace(SETTINGS, epsilon=e))) for e in POINT_MASS_EPSILONS]
    return {"configurations": len(rows), "a_side": a_side, "a_any": a_any, "v_any": v_any, "path_length": L,
            "a_cap": a_cap, "v_cap": v_cap, "T_lower": t_lb,
            "point_mass": [(a, *point_mass(a, v_cap, targets, x0)) for a in caps], "a_for_paper": hi, "close": close}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--restarts", type=int, default=12)
    parser.add_argument("--per-side", type=int, default=8)
    args = parser.parse_args(argv)
    h = hexagon_numbers(args.seed, args.restarts, args.per_side)
    print(f"{h['configurations']} IK configurations on the hexagon "
          f"({args.per_side} points per side x {args.restarts} restarts)")
    print(f"  a_side (along the side, LP)   [m/s^2]: {_spread(h['a_side'])}")
    print(f"  a_any  (largest |J qdd|)       [m/s^2]: {_spread(h['a_any'])}")
    print(f"  v_any  (largest |J qdot|)      [m/s]:   {_spread(h['v_any'])}")
    print(f"lower bound, any controller: L = {h['path_length']:.3f} m at |a| <= {h['a_cap']:.2f} m/s^2, "
          f"|v| <= {h['v_cap']:.2f} m/s: T_tot >= {h['T_lower']:.2f} s (Table I: 4.74-5.29 s)")
    paper = SCENARIOS["S2"].paper[0]
    print(f"eqs. (15)-(16) on a point mass, |v| <= {h['v_cap']:.2f} m/s (Table I's S2: T_tot {paper} s, e_d 0.0157):")
    for a, t, e_d in h["point_mass"]:
        print(f"  |xdd| <= {a:6.2f} m/s^2: T_tot {t:6.3f} s, mean e_d {e_d:.4f} rad")
    print(f"  smallest |xdd| bound with T_tot <= {paper} s: {h['a_for_paper']:.2f} m/s^2")
    print("the vertex tolerance decides T_tot: a point mass that follows eq. (15) closely (|xdd| <= 1000 m/s^2):")
    for eps, t, e_d in h["close"]:
        print(f"  epsilon {eps * 100:.1f} cm: T_tot {t:.3f} s, mean e_d {e_d:.4f} rad")


if __name__ == "__main__":
    main()
