"""Where the two Davies models of the P3R lose rank (Sec. 6, Eq. 10 and 11).

Factoring the determinants of the secondary network matrices (see
:mod:`p3rlib.kinematics.symbolic`) gives, at a closed configuration,

* ``det N_s1 = rho * (C - B) x (D - B)``: model 1 fails when carriage ``B``,
  elbow ``C`` and wrist ``D`` are collinear (``rho`` = centre-elbow distance > 0);
* ``det N_s2 = (x_B - x_C) * (D - C) x (O - C)``: model 2 fails when link B-C is
  vertical (the carriage then moves the elbow only to second order) or when the
  obstacle centre ``O``, the elbow and the wrist are collinear (the self-motion
  then moves the elbow tangentially to the clearance circle).

The functions here evaluate those factors and the condition numbers along a run.
"""

from __future__ import annotations

import math

import numpy as np

from ..kinematics.davies import condition_number, unit_free_scaling
from ..kinematics.screws import adjoint, check_scalar, check_vector
from ..p3r.robot import P3R, closed_form_configuration
from ..p3r.simulation import Result, robot_of

__all__ = ["singularity_factors", "model_conditions", "unit_dependence", "origin_dependence",
           "self_motion_scan"]


def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def singularity_factors(robot: P3R, q) -> dict[str, float]:
    """The closed-form factors of ``det N_s1`` and ``det N_s2`` at configuration ``q``.

    Returns
    -------
    dict
        ``bcd`` = (C - B) x (D - B) (m^2), ``rho`` = |C - O| (m), ``det1`` = rho * bcd,
        ``bc_dx`` = x_B - x_C (m), ``ocd`` = (D - C) x (O - C) (m^2),
        ``det2`` = bc_dx * ocd (both determinants in m^3), and the dimensionless
        ``ocd_sin`` (sine of the angle between C->D and C->O) and ``bc_cos`` (cosine
        of link B-C's angle to x).

    Examples
    --------
    >>> robot = P3R()
    >>> q = robot.configuration([2.1, np.pi / 2, -np.pi / 2, 0.0])   # B-C vertical
    >>> singularity_factors(robot, q)["det2"]
    0.0
    """
    p = robot.points(q)
    b, c, d = p["B"], p["C"], p["D"]
    o = np.asarray(robot.obstacle_center, dtype=float)
    bcd = _cross(c - b, d - b)
    rho = float(np.hypot(*(c - o)))
    ocd = _cross(d - c, o - c)
    bc_dx = float(b[0] - c[0])
    return {"bcd": bcd, "rho": rho, "det1": rho * bcd, "bc_dx": bc_dx, "ocd": ocd,
            "det2": bc_dx * ocd,
            "ocd_sin": ocd / (float(np.hypot(*(d - c))) * rho),
            "bc_cos": -bc_dx / float(np.hypot(*(c - b)))}


def model_conditions(result: Result) -> dict[str, np.ndarray]:
    """2-norm condition numbers of ``N_s`` of both models at every sample of a run.

    Returns
    -------
    dict
        ``t`` (s), ``cond1``, ``cond2`` (numpy.linalg.cond of N_s1, N_s2), and the
        factors ``ocd_sin`` and ``bc_cos`` of :func:`singularity_factors`, shape (n,).

    Examples
    --------
    >>> from p3rlib.p3r.simulation import simulate
    >>> c = model_conditions(simulate(method="smooth"))
    >>> c["cond1"].shape, bool(np.all(c["cond2"] >= 1.0))
    ((1001,), True)
    """
    robot = robot_of(result.scenario)
    s1 = robot.model(1).secondary_index
    s2 = robot.model(2).secondary_index
    out = {k: np.empty(len(result.t)) for k in ("cond1", "cond2", "ocd_sin", "bc_cos")}
    for i, q in enumerate(result.q):
        N = robot.network_matrix(q)
        out["cond1"][i] = np.linalg.cond(N[:, s1])
        out["cond2"][i] = np.linalg.cond(N[:, s2])
        f = singularity_factors(robot, q)
        out["ocd_sin"][i], out["bc_cos"][i] = f["ocd_sin"], f["bc_cos"]
    out["t"] = result.t.copy()
    return out


def unit_dependence(robot: P3R, q, model: int, scale: float = 1000.0) -> dict[str, float]:
    """Condition numbers of ``N_s`` with lengths in m and in ``m / scale`` (default mm).

    Writing lengths in another unit multiplies the linear rows of ``N`` by
    ``scale`` (``v = [y, -x] omega`` of a revolute grows with the numbers ``x, y``)
    and leaves a prismatic column ``[0, u]`` as it is once its rate is in the new
    unit too, so ``N_mm = R N C`` with ``R`` scaling the linear rows and ``C``
    dividing the prismatic columns by ``scale``. The plain 2-norm condition number
    changes under that; the unit-free one of
    :func:`p3rlib.kinematics.davies.condition_number` does not.

    Returns
    -------
    dict
        ``plain_m``, ``plain_scaled`` (numpy.linalg.cond), ``unit_free_m``,
        ``unit_free_scaled``.

    Examples
    --------
    >>> robot = P3R()
    >>> q = robot.configuration([2.1, 1.2, -0.9, 0.3])
    >>> u = unit_dependence(robot, q, 1)
    >>> bool(u["plain_scaled"] > 10 * u["plain_m"])
    True
    >>> bool(np.isclose(u["unit_free_m"], u["unit_free_scaled"]))
    True
    """
    scale = check_scalar(scale, "scale", positive=True, expected="a positive factor")
    N = robot.network_matrix(q)
    s_idx = robot.model(model).secondary_index
    rows = np.where(np.arange(N.shape[0]) % 3 == 0, 1.0, scale)
    prismatic = np.abs(N[0::3]).max(axis=0) == 0          # no rotation in any circuit
    cols = np.where(prismatic, 1.0 / scale, 1.0)
    N_scaled = rows[:, None] * N * cols[None, :]
    return {"plain_m": float(np.linalg.cond(N[:, s_idx])),
            "plain_scaled": float(np.linalg.cond(N_scaled[:, s_idx])),
            "unit_free_m": condition_number(N[:, s_idx], 3),
            "unit_free_scaled": condition_number(N_scaled[:, s_idx], 3)}


def origin_dependence(robot: P3R, q, model: int = 1, origin=(0.0, -20.0),
                      primary_rates=None) -> dict:
    """What moving the world origin does to the screws, to ``kappa(N_s)`` and to the rates.

    A revolute screw ``[1, y, -x]`` carries the position of its axis *relative to the
    origin* in its moment part, so moving the origin to the point ``origin`` (given
    in the old coordinates) replaces every column ``S`` of each circuit's block by
    ``Ad(T) S`` with ``T`` the translation by ``-origin`` (Sec. 3.1, the adjoint of
    :func:`p3rlib.kinematics.screws.adjoint`). The same joint rates close the
    circuits in both frames, so the motion is the same; the unit-free condition
    number is not, because its characteristic length (the largest moment of a
    rotating column) grows with the distance from the origin.

    Parameters
    ----------
    robot : P3R
    q : array_like, shape (10,)
        A closed configuration.
    model : {1, 2}
    origin : (float, float)
        The new origin in the old coordinates, m (default: 20 m along -y).
    primary_rates : array_like, optional
        Rates of the model's primaries; if given, the secondary rates are solved in
        both frames and their largest difference reported.

    Returns
    -------
    dict
        ``kappa`` and ``kappa_moved`` (unit-free condition numbers of ``N_s``),
        ``length`` and ``length_moved`` (the characteristic lengths, m),
        ``N`` and ``N_moved`` (the network matrices), and with ``primary_rates``
        also ``rates``, ``rates_moved`` and ``rate_change`` (largest difference).

    Examples
    --------
    >>> from p3rlib.p3r import Scenario, initial_configuration
    >>> o = origin_dependence(P3R(), initial_configuration(Scenario()), 1)
    >>> round(o["kappa"], 1), round(o["kappa_moved"])
    (37.7, 249)
    """
    d = check_vector(origin, "origin", 2)
    if model not in (1, 2):
        raise ValueError(f"model must be 1 or 2, got {model!r}")
    T = np.eye(3)
    T[:2, 2] = -d
    N = robot.network_matrix(q)
    N_moved = np.kron(np.eye(N.shape[0] // 3), adjoint(T)) @ N
    m = robot.model(model)
    s, p = m.secondary_index, m.primary_index
    out = {"N": N, "N_moved": N_moved}
    for key, M in (("", N), ("_moved", N_moved)):
        out["kappa" + key] = condition_number(M[:, s], 3)
        rows, _ = unit_free_scaling(M[:, s], 3)
        out["length" + key] = float(1.0 / rows[1])
    if primary_rates is not None:
        qp = check_vector(primary_rates, "primary_rates", len(p))
        for key, M in (("", N), ("_moved", N_moved)):
            out["rates" + key] = -np.linalg.solve(M[:, s], M[:, p] @ qp)
        out["rate_change"] = float(np.abs(out["rates"] - out["rates_moved"]).max())
    return out


def self_motion_scan(robot: P3R, pose, q_A, elbow: str = "up") -> dict[str, np.ndarray]:
    """Self-motion of the robot with the tool held at ``pose``: the carriage slides.

    For each carriage position in ``q_A`` (m) the closed-form inverse kinematics
    gives the configuration; out-of-reach positions give NaN rows.

    Returns
    -------
    dict
        ``q_A`` (m), ``q`` (shape (n, 10)), ``det1``, ``det2`` (numpy.linalg.det of
        N_s1, N_s2), ``cond1``, ``cond2``, and the factors ``det1_closed``,
        ``det2_closed`` of :func:`singularity_factors`.

    Examples
    --------
    >>> s = self_motion_scan(P3R(), [4.5, 0.9, np.pi / 3], [1.0, 2.0])
    >>> bool(np.allclose(s["det2"], s["det2_closed"]))
    True
    """
    q_A = np.asarray(q_A, dtype=float)
    s1 = robot.model(1).secondary_index
    s2 = robot.model(2).secondary_index
    keys = ("det1", "det2", "cond1", "cond2", "det1_closed", "det2_closed")
    out = {k: np.full(q_A.size, math.nan) for k in keys}
    out["q"] = np.full((q_A.size, 10), math.nan)
    for i, a in enumerate(q_A):
        try:
            q = closed_form_configuration(robot, pose, float(a), elbow)
        except ValueError:
            continue
        N = robot.network_matrix(q)
        out["q"][i] = q
        out["det1"][i] = np.linalg.det(N[:, s1])
        out["det2"][i] = np.linalg.det(N[:, s2])
        out["cond1"][i] = np.linalg.cond(N[:, s1])
        out["cond2"][i] = np.linalg.cond(N[:, s2])
        f = singularity_factors(robot, q)
        out["det1_closed"][i], out["det2_closed"][i] = f["det1"], f["det2"]
    out["q_A"] = q_A
    return out

