"""The experiment's parameters: a frozen scenario read from JSON or a dict (paper Sec. 7).

Every key is optional; missing keys take the paper's values (Sec. 7, Eq. 12) or,
where the paper is silent, our reconstruction: each choice and its measured reason
is listed by :func:`p3rlib.studies.reconstruction_choices` and in the scorecard
that ``python -m p3rlib reproduce`` writes. ``q_A0`` and ``v_A`` default to round
values inside the windows that reproduce the paper's event times; ``reproduce`` fits
them. SI units throughout.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ..arms.loop import MAX_STEPS, MIN_DT, sample_count
from ..arms.policy import TRIGGERS
from ..files import read_json, shorten
from ..kinematics.polynomials import MAX_TRANSITION, check_transition
from ..kinematics.screws import check_scalar, describe_value

__all__ = ["Trajectory", "Scenario", "load_scenario", "PAPER_DEFAULTS", "TRIGGERS",
           "MAX_STEPS", "MIN_DT", "MAX_TRANSITION", "MAX_SCENARIO_BYTES"]

#: Largest scenario file read, in bytes: a scenario is a few hundred bytes, so a file
#: of a mebibyte is not one (``/dev/zero``, a log); it is refused unread.
MAX_SCENARIO_BYTES: int = 1 << 20

# TRIGGERS (the values of Scenario.trigger), MAX_STEPS (the most samples a scenario may
# ask for) and MIN_DT (the smallest time step) are the arms' (p3rlib.arms.policy and
# p3rlib.arms.loop): one bound for every scenario, the P3R's and any arm's.

# MAX_TRANSITION (the longest t_in and t_out) lives with the polynomials it protects


@dataclass(frozen=True)
class Trajectory:
    """Desired tool motion of Eq. (12), read as an ellipse with a swinging tool angle.

    ``p(t) = center + (a cos(rate t), b sin(rate t))`` and
    ``phi(t) = phi0 - phi_amp sin(rate t)``.

    Parameters
    ----------
    center : (float, float)
        Centre in m (paper: (4, 0.9)).
    semi_axes : (float, float)
        ``(a, b)`` in m (paper: 0.5 and 0.6).
    rate : float
        Angular rate in rad/s. The paper prints pi/2 in the x term and a typo in
        the y term, and calls the path a semi-circle (rate pi); pi/2 on every term
        is the reading the reported times allow (:mod:`p3rlib.studies.rate_reading`).
    phi0, phi_amp : float
        Tool angle offset and swing in rad (paper: pi/3 and 0.4).

    Examples
    --------
    >>> tr = Trajectory()
    >>> np.round(tr.pose(0.0), 6)
    array([4.5     , 0.9     , 1.047198])
    """

    center: tuple[float, float] = (4.0, 0.9)
    semi_axes: tuple[float, float] = (0.5, 0.6)
    rate: float = math.pi / 2
    phi0: float = math.pi / 3
    phi_amp: float = 0.4

    def __post_init__(self):
        for k, v in _trajectory_fields(asdict(self)).items():
            object.__setattr__(self, k, v)

    def pose(self, t):
        """Desired ``(x, y, phi)`` at time(s) ``t`` in s; shape ``(3,)`` or ``(3, n)``."""
        t = np.asarray(t, dtype=float)
        w = self.rate * t
        return np.array([self.center[0] + self.semi_axes[0] * np.cos(w),
                         self.center[1] + self.semi_axes[1] * np.sin(w),
                         self.phi0 - self.phi_amp * np.sin(w)])

    def velocity(self, t):
        """Desired ``(x_dot, y_dot, phi_dot)`` in m/s, m/s, rad/s."""
        t = np.asarray(t, dtype=float)
        w = self.rate * t
        r = self.rate
        return np.array([-self.semi_axes[0] * r * np.sin(w),
                         self.semi_axes[1] * r * np.cos(w),
                         -self.phi_amp * r * np.cos(w)])


@dataclass(frozen=True)
class Scenario:
    """All parameters of one run of the P3R experiment.

    Attributes
    ----------
    duration, dt : float
        Experiment time and time step, s.
    links : (float, float, float)
        Link lengths B-C, C-D, D-tool, m.
    obstacle_center : (float, float)
        m.
    obstacle_radius, clearance_limit : float
        m; the limit is the clearance ``q_lim`` held in avoid-collision.
    t_in, t_out : float
        Durations of the input and output transitions, s.
    q_A0 : float
        Initial carriage position, m (reconstructed).
    v_A : float
        Carriage velocity imposed in model 1, m/s (reconstructed).
    elbow : str
        ``"up"`` or ``"down"``: the elbow solution with the larger / smaller y at t = 0.
    trajectory : Trajectory
        A dict of some of its fields is accepted too (the rest keep their defaults).
    differentiation : str
        How reported accelerations come from the Davies velocities: ``"central"``
        (numpy.gradient) or ``"backward"`` (one-step difference).
    output_end : str
        End rate and acceleration of the output quartic: ``"exit"`` takes model 1's
        values at the instant of exit detection (the paper's reading); ``"matched"``
        solves for the values model 1 has at the end of the transition.
    trigger : str
        When the smooth method starts the input transition: ``"limit"`` (the
        paper, Sec. 5) when the clearance reaches ``clearance_limit`` while still
        approaching; ``"anticipate"`` one step before the quintic started from the
        current clearance, rate and acceleration would dip below the limit
        (:func:`p3rlib.p3r.switching.undershoot_margin`), or at the limit, whichever is
        first. The abrupt method always switches at the limit.

    Raises
    ------
    ValueError
        For a field of the wrong type or out of range, with a one-line message that
        names it. Numbers may be Python or numpy numbers (not ``bool``); they are
        stored as floats. ``duration / dt`` may ask for at most :data:`MAX_STEPS`
        samples, ``dt`` is at least :data:`MIN_DT`, and ``t_in`` and ``t_out`` last at
        least one step ``dt``: a shorter transition has no sample inside it.

    Examples
    --------
    >>> sc = Scenario()
    >>> sc.n_steps, sc.obstacle_center, round(sc.t_in, 3)
    (1001, (2.1, 3.5), 0.333)
    >>> Scenario(t_out=0.0005)
    Traceback (most recent call last):
    ...
    ValueError: t_out (0.0005 s) must be at least dt (0.001 s): a transition shorter \
than one time step has no sample inside it
    """

    duration: float = 1.0
    dt: float = 0.001
    links: tuple[float, float, float] = (2.0, 2.0, 1.0)
    obstacle_center: tuple[float, float] = (2.1, 3.5)
    obstacle_radius: float = 0.8
    clearance_limit: float = 0.8
    t_in: float = 0.333
    t_out: float = 0.033
    q_A0: float = 2.44
    v_A: float = -0.1
    elbow: str = "up"
    trajectory: Trajectory = field(default_factory=Trajectory)
    differentiation: str = "central"
    output_end: str = "matched"
    trigger: str = "limit"

    def __post_init__(self):
        _validate(self)

    @property
    def n_steps(self) -> int:
        """Number of samples, t = 0 included: ``floor(duration / dt) + 1``
        (:func:`~p3rlib.arms.loop.sample_count`)."""
        return _n_steps(self.duration, self.dt)

    def replace(self, **changes) -> Scenario:
        """A copy with some fields replaced (``trajectory`` may be a dict of its fields).

        Like :func:`dataclasses.replace`, and the new values are validated the same way.

        Examples
        --------
        >>> Scenario().replace(dt=0.002).n_steps
        501
        """
        _no_unknown(changes, _TYPES, "scenario")
        tr = changes.get("trajectory")
        if isinstance(tr, dict):
            changes["trajectory"] = replace(self.trajectory, **_trajectory_fields(tr))
        return replace(self, **changes)

    def to_dict(self) -> dict:
        """Plain JSON-ready dict that :func:`load_scenario` reads back."""
        d = asdict(self)
        d["trajectory"] = asdict(self.trajectory)
        for k, v in list(d.items()):
            if isinstance(v, tuple):
                d[k] = list(v)
        for k, v in list(d["trajectory"].items()):
            if isinstance(v, tuple):
                d["trajectory"][k] = list(v)
        return d


# -- the one validation layer: every field of a Scenario or Trajectory passes here -------
def _finite(x, name) -> float:
    """A finite real number (Python or numpy, not bool) as a float."""
    return check_scalar(x, name)


def _positive(x, name, allow_zero=False) -> float:
    return check_scalar(x, name, positive=True, allow_zero=allow_zero)


def _tuple(v, n, name) -> tuple[float, ...]:
    if isinstance(v, np.ndarray) and v.ndim == 1:
        v = v.tolist()
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ValueError(f"{name} must be a list of {n} numbers, got {describe_value(v)}")
    return tuple(_finite(x, name) for x in v)


def _no_unknown(data, allowed, what: str) -> None:
    """A ValueError listing the keys of ``data`` not in ``allowed`` (each cut to 40
    characters, at most five of them: a 1 MB key gives a short line)."""
    unknown = sorted(set(data) - set(allowed), key=str)
    if unknown:
        shown = [shorten(repr(k), 40) for k in unknown[:5]]
        more = f" and {len(unknown) - 5} more" if len(unknown) > 5 else ""
        raise ValueError(f"unknown {what} key(s) [{', '.join(shown)}]{more}; allowed: "
                         f"{sorted(allowed)}")


def _choice(v, name, allowed) -> str:
    if not isinstance(v, str):
        raise ValueError(f"{name} must be a string, got {describe_value(v)}")
    if v not in allowed:
        names = [repr(a) for a in allowed]
        raise ValueError(f"{name} must be {', '.join(names[:-1])} or {names[-1]}, "
                         f"got {describe_value(v)}")
    return str(v)


def _n_steps(duration: float, dt: float) -> int:
    """``floor(duration / dt) + 1`` samples, at most :data:`MAX_STEPS`."""
    ratio = duration / dt
    if not ratio + 1e-9 < MAX_STEPS:  # also inf (1e308 / 1e-3) and nan
        mb = MAX_STEPS * 10 * 8 / 1e6
        # exact near the bound (1,000,001 is not "1e+06"), rounded far past it
        asked = f"{math.floor(ratio) + 1:,}" if ratio < 1e7 else f"{ratio + 1:.3g}"
        raise ValueError(f"duration / dt = {duration:g} s / {dt:g} s asks for {asked} "
                         f"steps; at most {MAX_STEPS:,} steps are allowed ({mb:.0f} MB for "
                         f"each array of 10 joint columns, and a run keeps several): raise "
                         f"dt or shorten duration")
    return sample_count(duration, dt)


_CHOICES = {"elbow": ("up", "down"), "differentiation": ("central", "backward"),
            "output_end": ("exit", "matched"), "trigger": TRIGGERS}


def _validate(sc: Scenario) -> None:
    """Check and normalize every field of ``sc`` in place (numbers become floats)."""
    def put(name, value):
        object.__setattr__(sc, name, value)

    put("duration", _positive(sc.duration, "duration"))
    put("dt", _positive(sc.dt, "dt"))
    if sc.dt > sc.duration:
        raise ValueError(f"dt ({sc.dt} s) must not exceed duration ({sc.duration} s)")
    if sc.dt < MIN_DT:
        raise ValueError(f"dt must be at least {MIN_DT:g} s, got {sc.dt!r}")
    _n_steps(sc.duration, sc.dt)  # before anything is allocated for the run
    for name in ("t_in", "t_out", "obstacle_radius"):
        put(name, _positive(getattr(sc, name), name, allow_zero=(name == "obstacle_radius")))
    for name in ("t_in", "t_out"):
        if getattr(sc, name) < sc.dt:
            raise ValueError(f"{name} ({getattr(sc, name)} s) must be at least dt ({sc.dt} s): "
                             f"a transition shorter than one time step has no sample "
                             f"inside it")
        check_transition(getattr(sc, name), name)
    put("clearance_limit", _finite(sc.clearance_limit, "clearance_limit"))
    if sc.clearance_limit <= 0:
        raise ValueError(f"clearance_limit must be > 0 m, got {sc.clearance_limit}")
    put("q_A0", _finite(sc.q_A0, "q_A0"))
    put("v_A", _finite(sc.v_A, "v_A"))
    for name, allowed in _CHOICES.items():
        put(name, _choice(getattr(sc, name), name, allowed))
    put("links", _tuple(sc.links, 3, "links"))
    if min(sc.links) <= 0:
        raise ValueError(f"links must be positive lengths in m, got {list(sc.links)}")
    if not math.isfinite(sum(sc.links)):
        raise ValueError(f"links are too long: their sum overflows, got {list(sc.links)}")
    put("obstacle_center", _tuple(sc.obstacle_center, 2, "obstacle_center"))
    tr = sc.trajectory
    if isinstance(tr, dict):
        put("trajectory", Trajectory(**_trajectory_fields(tr)))
    elif not isinstance(tr, Trajectory):
        raise ValueError(f"trajectory must be a Trajectory or a dict of its fields "
                         f"{sorted(_TRAJ_KEYS)}, got {describe_value(tr)}")


_TRAJ_KEYS = {"center", "semi_axes", "rate", "phi0", "phi_amp"}
_TYPES = {"duration": float, "dt": float, "links": list, "obstacle_center": list,
          "obstacle_radius": float, "clearance_limit": float, "t_in": float, "t_out": float,
          "q_A0": float, "v_A": float, "elbow": str, "trajectory": dict,
          "differentiation": str, "output_end": str, "trigger": str}


def _trajectory_fields(d: dict) -> dict:
    _no_unknown(d, _TRAJ_KEYS, "trajectory")
    out = {}
    for k, v in d.items():
        if k in ("center", "semi_axes"):
            out[k] = _tuple(v, 2, f"trajectory.{k}")
        else:
            out[k] = _finite(v, f"trajectory.{k}")
    return out


#: The scenario dictionary of the defaults, for reference and for the CLI.
PAPER_DEFAULTS: dict = {}


def load_scenario(source=None) -> Scenario:
    """Read a scenario from a JSON file path, a JSON string path, or a dict.

    Parameters
    ----------
    source : str, pathlib.Path, dict or None
        ``None`` gives the defaults.

    Returns
    -------
    Scenario

    Raises
    ------
    ValueError
        For a missing or malformed file, an unknown key or a wrong type, with a
        one-line message.

    Examples
    --------
    >>> load_scenario({"dt": 0.002, "trajectory": {"rate": 3.0}}).trajectory.rate
    3.0
    >>> load_scenario({"dtt": 0.002})
    Traceback (most recent call last):
    ...
    ValueError: unknown scenario key(s) ['dtt']; allowed: ['clearance_limit', 'differentiation', \
'dt', 'duration', 'elbow', 'links', 'obstacle_center', 'obstacle_radius', 'output_end', 'q_A0', \
't_in', 't_out', 'trajectory', 'trigger', 'v_A']
    """
    if source is None:
        return Scenario()
    if isinstance(source, Scenario):
        return source
    if isinstance(source, (str, Path)):
        path = Path(source)
        data = read_json(path, MAX_SCENARIO_BYTES, "scenario file",
                         " (a scenario is one object of numbers, strings and lists)")
    elif isinstance(source, dict):
        data = source
    else:
        raise ValueError(f"a scenario is a JSON file path or a dict, got {type(source).__name__}")
    if not isinstance(data, dict):
        raise ValueError(f"a scenario must be a JSON object, got {type(data).__name__}")
    _no_unknown(data, _TYPES, "scenario")
    tr = data.get("trajectory")
    if "trajectory" in data and not isinstance(tr, (dict, Trajectory)):
        raise ValueError(f"trajectory must be an object, got {describe_value(tr)}")
    return Scenario(**data)  # Scenario checks and converts every field


PAPER_DEFAULTS.update(Scenario().to_dict())
