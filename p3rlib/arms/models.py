"""Davies models of an arm's mechanism: choosing the primaries (Eq. 10-11, generalised).

A model is a choice of primaries: the joints whose rates are imposed. The rest are
secondaries, solved from ``N_p q_dot_p + N_s q_dot_s = 0`` (Eq. 7), which needs
``N_s`` square and regular. For an arm with ``r`` degrees of redundancy over its
main task (7 joints against a 6-dof tool pose: ``r = 1``):

* **model 1** (Eq. 10, Sec. 4.1): the main task's virtual joints and ``r`` joints
  of the arm; those arm joints fix the self-motion, and every secondary task is
  only watched;
* **model 2** (Eq. 11, Sec. 4.2): the main task's virtual joints and the secondary
  task's output (the clearance ``q_pr``), plus ``r - 1`` arm joints if the task
  does not take all the redundancy.

:func:`select_model` checks a choice the user makes; :func:`propose_primaries`
ranks every admissible choice by the unit-free condition number of ``N_s``
(:class:`~p3rlib.kinematics.davies.DaviesModel` with the arm's characteristic
length, its moments about the centroid of the revolute axes: frame-free, the world
origin does not change it), and :func:`model_pair` gives the best models 1 and 2 for a
secondary task.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..kinematics.chains import ClosedMechanism
from ..kinematics.davies import (
    COND_LIMIT,
    DaviesModel,
    PrimaryChoiceError,
    SingularNetworkError,
)
from ..kinematics.graph import names_tuple
from ..kinematics.screws import check_scalar, describe_value
from .tasks import MOMENTS, ClearanceTask, JointLimitMargin, TaskMechanism

__all__ = ["PrimaryChoice", "select_model", "propose_primaries", "model_pair"]

#: Enumerating more choices than this is refused (give ``fixed`` or ``candidates``).
MAX_CHOICES = 100_000


@dataclass(frozen=True)
class PrimaryChoice:
    """One admissible choice of primaries and how well it is conditioned.

    Attributes
    ----------
    primaries : tuple of str
        Joint names (the fixed ones first).
    condition_number : float
        Unit-free condition number of ``N_s`` at the configuration it was ranked at
        (1 is perfect; :data:`~p3rlib.kinematics.davies.COND_LIMIT` counts as
        singular).
    model : DaviesModel
        The split itself.

    Examples
    --------
    >>> from p3rlib.arms import ToolTask, TaskMechanism, p3r_arm
    >>> mech = TaskMechanism(ToolTask(p3r_arm()))
    >>> best = propose_primaries(mech, mech.configuration([0.5, 1.2, -0.8, 0.3]), top=1)[0]
    >>> best.primaries, best.model.secondaries
    (('px', 'py', 'rz', 'B'), ('A', 'C', 'D'))
    """

    primaries: tuple[str, ...]
    condition_number: float
    model: DaviesModel

    def __repr__(self) -> str:
        return (f"PrimaryChoice(primaries={list(self.primaries)}, "
                f"condition_number={self.condition_number:.4g})")


def _resolve(mech: ClosedMechanism, names) -> tuple[str, ...]:
    if isinstance(mech, TaskMechanism):
        return mech.resolve(names)
    names = names_tuple(names, "primaries", unique=False, allow_empty=True)
    mech.index(names)  # unknown names: a ValueError listing the joints
    return names


def _check_mech(mech) -> ClosedMechanism:
    if not isinstance(mech, ClosedMechanism):
        raise ValueError(f"mechanism must be a TaskMechanism or a ClosedMechanism, "
                         f"got {type(mech).__name__}")
    return mech


def _length(mech: ClosedMechanism, length) -> float | None:
    if length is not None:
        return check_scalar(length, "length", positive=True,
                            expected="a positive finite length in m")
    return mech.arm.length if isinstance(mech, TaskMechanism) else None


def _count(mech: ClosedMechanism) -> int:
    return len(mech.joint_names) - mech.lam * len(mech.circuits)


def _conditioned(model: DaviesModel, N: np.ndarray) -> float:
    """Unit-free condition number of ``N_s``; ``SingularNetworkError`` at the limit."""
    return model.check(N[:, model.secondary_index])


def select_model(mechanism: ClosedMechanism, primaries: Sequence[str], q=None,
                 length: float | None = None) -> DaviesModel:
    """The Davies model of user-chosen ``primaries``, validated.

    Parameters
    ----------
    mechanism : TaskMechanism or ClosedMechanism
    primaries : sequence of str
        Joint names; with a :class:`~p3rlib.arms.tasks.TaskMechanism` also task names
        (a task stands for its outputs).
    q : array_like, optional
        A configuration at which ``N_s`` must be regular.
    length : float, optional
        Characteristic length of the singularity test (default: the arm's).

    Returns
    -------
    DaviesModel

    Raises
    ------
    PrimaryChoiceError
        Unknown names, a joint named twice, or the wrong number of primaries (the
        message says how many the mechanism needs).
    SingularNetworkError
        If ``N_s`` is singular at ``q`` (unit-free condition number at or above
        :data:`~p3rlib.kinematics.davies.COND_LIMIT`); its message names the
        primaries and the secondaries that lose their solution.

    Examples
    --------
    >>> from p3rlib.arms import ToolTask, TaskMechanism, panda_arm
    >>> arm = panda_arm()
    >>> mech = TaskMechanism(ToolTask(arm))
    >>> q = mech.configuration([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0])
    >>> select_model(mech, ["tool", "j3"], q).primaries
    ('px', 'py', 'pz', 'rx', 'ry', 'rz', 'j3')
    >>> try:        # j2 = 0: the axes of j1 and j3 are one line, j2 cannot fix the self-motion
    ...     select_model(mech, ["tool", "j2"], q)
    ... except ValueError as e:
    ...     print(str(e)[:75])
    secondary network matrix N_s is singular (condition number inf); the second
    """
    mech = _check_mech(mechanism)
    joints = _resolve(mech, primaries)
    need = _count(mech)
    if len(set(joints)) != len(joints):
        twice = sorted({j for j in joints if joints.count(j) > 1})
        raise PrimaryChoiceError(f"primaries name joints {twice} more than once")
    if len(joints) != need:
        raise PrimaryChoiceError(
            f"{len(joints)} primaries given ({', '.join(joints) or 'none'}), but the mechanism "
            f"needs {need}: {len(mech.joint_names)} joints - {mech.lam * len(mech.circuits)} "
            f"circulation equations")
    model = DaviesModel(mech.graph, joints, tuple(mech.circuits), mech.lam,
                        _length(mech, length), MOMENTS)
    if q is not None:
        N = mech.network_matrix(q)
        try:
            _conditioned(model, N)
        except SingularNetworkError as e:
            raise SingularNetworkError(
                e.condition_number, e.joints,
                f"the primaries {list(joints)} do not determine them at this configuration "
                f"(choose another primary instead of one of "
                f"{[j for j in joints if j not in _fixed_default(mech)] or list(joints)})"
            ) from None
    return model


def _fixed_default(mech: ClosedMechanism) -> tuple[str, ...]:
    return mech.main.outputs if isinstance(mech, TaskMechanism) else ()


def _candidates_default(mech: ClosedMechanism, fixed: tuple[str, ...]) -> tuple[str, ...]:
    if isinstance(mech, TaskMechanism):
        pool = list(mech.arm.joints)
        for t in mech.secondaries:
            pool.extend(j for j in t.outputs if j not in pool)
    else:
        pool = list(mech.joint_names)
    return tuple(j for j in pool if j not in fixed)


def propose_primaries(mechanism: ClosedMechanism, q, *, fixed: Sequence[str] | None = None,
                      candidates: Sequence[str] | None = None, top: int | None = 3,
                      length: float | None = None) -> list[PrimaryChoice]:
    """The best-conditioned admissible choices of primaries at ``q``, best first.

    Every choice is ``fixed`` plus as many ``candidates`` as the mechanism still
    needs; a choice is admissible when ``N_s`` is regular, i.e. its unit-free
    condition number (:meth:`~p3rlib.kinematics.davies.DaviesModel.check` with
    ``length``) is below :data:`~p3rlib.kinematics.davies.COND_LIMIT`. They are
    ranked by that condition number, the bound on how much the secondary rates can
    exceed the primary rates in the arm's own length.

    Parameters
    ----------
    mechanism : TaskMechanism or ClosedMechanism
    q : array_like
        The configuration (full joint vector).
    fixed : sequence of str, optional
        Primaries in every choice (joint or task names). Default: the main task's
        imposed virtual joints (its ``outputs``) for a
        :class:`~p3rlib.arms.tasks.TaskMechanism` (the tool trajectory is always
        imposed), none otherwise.
    candidates : sequence of str, optional
        Where the other primaries are picked. Default: the arm's joints and the
        secondary tasks' outputs (the clearance ``pr``), for a ``TaskMechanism``;
        every other joint otherwise.
    top : int or None
        How many to return (``None``: all admissible ones).
    length : float, optional
        Characteristic length (default: the arm's).

    Returns
    -------
    list of PrimaryChoice

    Raises
    ------
    ValueError
        On a bad argument, too many combinations (more than 100,000), or when no
        choice is admissible (the message gives the best condition number found).

    Examples
    --------
    The Panda closed by its tool pose: which arm joint should fix the self-motion?

    >>> from p3rlib.arms import ToolTask, TaskMechanism, panda_arm
    >>> arm = panda_arm()
    >>> mech = TaskMechanism(ToolTask(arm))
    >>> q = mech.configuration([0.3, -0.4, 0.5, -1.8, 0.4, 1.5, 0.2])
    >>> [c.primaries[-1] for c in propose_primaries(mech, q, top=3)]
    ['j1', 'j5', 'j3']
    """
    mech = _check_mech(mechanism)
    fixed = _fixed_default(mech) if fixed is None else _resolve(mech, fixed)
    if len(set(fixed)) != len(fixed):
        raise ValueError(f"fixed names a joint twice: {list(fixed)}")
    if candidates is None:
        cand = _candidates_default(mech, fixed)
    else:
        cand = tuple(dict.fromkeys(j for j in _resolve(mech, candidates) if j not in fixed))
    if top is not None and (isinstance(top, (bool, np.bool_))
                            or not isinstance(top, (int, np.integer)) or top < 1):
        raise ValueError(f"top must be a positive integer or None, got {describe_value(top)}")
    k = _count(mech) - len(fixed)
    if k < 0:
        raise ValueError(f"fixed names {len(fixed)} primaries, but the mechanism needs only "
                         f"{_count(mech)}")
    if k > len(cand):
        raise ValueError(f"{k} more primaries are needed, but there are only {len(cand)} "
                         f"candidates: {list(cand)}")
    total = math.comb(len(cand), k)
    if total > MAX_CHOICES:
        raise ValueError(f"{total} choices of {k} among {len(cand)} candidates are too many "
                         f"to rank (at most {MAX_CHOICES}): fix more primaries or give fewer "
                         f"candidates")
    L = _length(mech, length)
    N = mech.network_matrix(q)
    found = []
    worst = math.inf
    for combo in itertools.combinations(cand, k):
        prim = (*fixed, *combo)
        model = DaviesModel(mech.graph, prim, tuple(mech.circuits), mech.lam, L, MOMENTS)
        try:
            c = _conditioned(model, N)
        except SingularNetworkError as e:
            worst = min(worst, e.condition_number)
            continue
        found.append(PrimaryChoice(prim, c, model))
    if not found:
        raise ValueError(f"no admissible choice of primaries at this configuration: every "
                         f"N_s of {list(fixed)} + {k} of {list(cand)} is singular (best "
                         f"condition number {worst:.3g}, limit {COND_LIMIT:.3g})")
    found.sort(key=lambda c: c.condition_number)
    return found if top is None else found[:int(top)]


def model_pair(mechanism: TaskMechanism, q, task: str, length: float | None = None
               ) -> tuple[PrimaryChoice, PrimaryChoice]:
    """Models 1 and 2 for the secondary task ``task``: the best-conditioned of each kind.

    Model 1 (watch the task): the main task's joints and the best-conditioned
    choice of arm joints. Model 2 (impose the task): the main task's joints, the
    task's outputs and, if the arm has more redundancy than the task takes, the
    best-conditioned choice of arm joints for the rest. For a 7-joint arm, a 6-dof
    tool task and a clearance: ``tool + j_k`` and ``tool + pr``.

    Parameters
    ----------
    mechanism : TaskMechanism
    q : array_like
        The configuration at which both are ranked.
    task : str
        A secondary task of ``mechanism``.
    length : float, optional

    Returns
    -------
    (PrimaryChoice, PrimaryChoice)

    Examples
    --------
    >>> from p3rlib.arms import ClearanceTask, ToolTask, TaskMechanism, panda_arm
    >>> arm = panda_arm()
    >>> mech = TaskMechanism(ToolTask(arm), [ClearanceTask(arm, "elbow", [0.5, 0, 0.6], 0.1)])
    >>> q = mech.configuration([0.3, -0.4, 0.5, -1.8, 0.4, 1.5, 0.2])
    >>> m1, m2 = model_pair(mech, q, "clearance")
    >>> m1.primaries[6:], m2.primaries[6:]
    (('j1',), ('clearance_pr',))
    """
    if not isinstance(mechanism, TaskMechanism):
        raise ValueError(f"mechanism must be a TaskMechanism, got {type(mechanism).__name__}")
    t = mechanism.tasks.get(task) if isinstance(task, str) else None
    if not isinstance(t, (ClearanceTask, JointLimitMargin)):
        raise ValueError(f"task must name a secondary task of the mechanism "
                         f"{[s.name for s in mechanism.secondaries]}, got {describe_value(task)}")
    main = mechanism.main.outputs
    arm = tuple(mechanism.arm.joints)
    m1 = propose_primaries(mechanism, q, fixed=main, candidates=arm, top=1, length=length)[0]
    fixed2 = (*main, *t.outputs)
    m2 = propose_primaries(mechanism, q, fixed=fixed2,
                           candidates=[j for j in arm if j not in t.outputs], top=1,
                           length=length)[0]
    return m1, m2
