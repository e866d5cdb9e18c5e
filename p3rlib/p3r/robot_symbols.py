"""The P3R's points as sympy symbols, to write Eq. (9) to (11) with letters.

:func:`p3r_point_symbols` names the points the P3R's screws depend on, and
:func:`p3r_values` gives their numbers at a configuration, so the symbolic
network matrix of :mod:`p3rlib.kinematics.symbolic` can be checked against the
numeric one.
"""

from __future__ import annotations

import numpy as np

__all__ = ["p3r_point_symbols", "p3r_values"]


def p3r_point_symbols() -> dict:
    """Sympy symbols for the points and the direction the P3R's screws depend on.

    Keys: ``x_B`` (carriage; the rail is y = 0), ``x_C, y_C`` (elbow), ``x_D, y_D``
    (wrist), ``x_T, y_T`` (tool point), ``x_O, y_O`` (obstacle centre) and
    ``u_x, u_y`` (unit vector from the obstacle centre to the elbow).

    Examples
    --------
    >>> sorted(p3r_point_symbols())[:3]
    ['u_x', 'u_y', 'x_B']
    """
    import sympy as sp

    names = "x_B x_C y_C x_D y_D x_T y_T x_O y_O u_x u_y"
    return {str(s): s for s in sp.symbols(names, real=True)}


def p3r_values(robot, q) -> dict:
    """Numeric values of :func:`p3r_point_symbols` at a closed configuration ``q``.

    Parameters
    ----------
    robot : p3rlib.p3r.robot.P3R
    q : array_like, shape (10,)
        Joint vector in the order of :data:`p3rlib.p3r.robot.JOINTS`.

    Returns
    -------
    dict
        Symbol -> float, ready for ``sympy.Matrix.subs``.

    Examples
    --------
    >>> from p3rlib.p3r.robot import P3R
    >>> robot = P3R()
    >>> v = p3r_values(robot, robot.configuration([0.5, np.pi / 2, -np.pi / 2, 0.0]))
    >>> round(v[p3r_point_symbols()["y_C"]], 12)
    2.0
    """
    s = p3r_point_symbols()
    p = robot.points(q)
    o = np.asarray(robot.obstacle_center, dtype=float)
    u = p["C"] - o
    u = u / np.linalg.norm(u)
    vals = {"x_B": p["B"][0], "x_C": p["C"][0], "y_C": p["C"][1], "x_D": p["D"][0],
            "y_D": p["D"][1], "x_T": p["tool"][0], "y_T": p["tool"][1], "x_O": o[0],
            "y_O": o[1], "u_x": u[0], "u_y": u[1]}
    return {s[k]: float(v) for k, v in vals.items()}
