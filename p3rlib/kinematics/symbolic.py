"""Planar screws and the network matrix in sympy, for showing Eq. (2) and (9) to (11).

The numeric code (:mod:`p3rlib.p3r.robot`) evaluates the same screws with floats; this
module writes them with symbols, so a notebook can display ``N``, ``N_p`` and
``N_s`` as matrices and factor their determinants. The convention is the one
used everywhere in p3rlib: a revolute at ``(x, y)`` is ``[1, y, -x]``, a
prismatic along ``(u_x, u_y)`` is ``[0, u_x, u_y]``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["revolute", "prismatic", "network_matrix"]


def revolute(x, y):
    """Normalized planar screw ``[1, y, -x]`` of a revolute joint at ``(x, y)``.

    Examples
    --------
    >>> import sympy as sp
    >>> x, y = sp.symbols("x y")
    >>> revolute(x, y).T
    Matrix([[1, y, -x]])
    """
    import sympy as sp

    return sp.Matrix([1, y, -x])


def prismatic(ux, uy):
    """Normalized planar screw ``[0, u_x, u_y]`` of a prismatic joint along ``(u_x, u_y)``.

    Examples
    --------
    >>> prismatic(1, 0).T
    Matrix([[0, 1, 0]])
    """
    import sympy as sp

    return sp.Matrix([0, ux, uy])


def network_matrix(circuit_matrix, screws: Sequence) -> object:
    """Symbolic network matrix: block row ``k`` is circuit ``k``'s signed screws.

    Parameters
    ----------
    circuit_matrix : array_like, shape (l, n)
        Entries +1, -1 or 0 (e.g. ``MechanismGraph.circuit_matrix``).
    screws : sequence of n sympy 3-vectors
        In the column order of ``circuit_matrix``.

    Returns
    -------
    sympy.Matrix, shape (3 l, n)

    Examples
    --------
    >>> N = network_matrix([[1, -1]], [revolute(0, 0), prismatic(0, 1)])
    >>> N
    Matrix([
    [1,  0],
    [0,  0],
    [0, -1]])
    """
    import sympy as sp

    B = np.asarray(circuit_matrix)
    if B.ndim != 2 or B.shape[1] != len(screws):
        raise ValueError(f"circuit matrix of shape {B.shape} does not fit {len(screws)} screws")
    N = sp.zeros(3 * B.shape[0], B.shape[1])
    for c in range(B.shape[0]):
        for j, s in enumerate(screws):
            N[3 * c:3 * c + 3, j] = int(round(B[c, j])) * sp.Matrix(s)
    return N
