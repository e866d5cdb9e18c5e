"""The experiment's parameters: a frozen scenario read from JSON or a dict (paper Sec. 7).

Every key is optional; missing keys take the paper's values (Sec. 7, Eq. 12) or,
where the paper is silent, our reconstruction: each choice and its measured reason
is listed by :func:`p3rlib.studies.reconstruction_choices` and in the scorecard
that ``python -m p3rlib reproduce`` writes. ``q_A0`` and ``v_A`` default to round
values inside the windows that reproduce the paper's event times; ``reproduce`` fits
them. SI units throughout.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

__all__ = ["Trajectory", "Scenario", "load_scenario", "PAPER_DEFAULTS", "TRIGGERS"]

#: Values of :attr:`Scenario.trigger`: the paper's trigger at the limit, or anticipating.
TRIGGERS: tuple[str, ...] = ("limit", "anticipate")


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
        the y term; pi/2 on every term is the reading that fits the reported times.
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

    Examples
    --------
    >>> sc = Scenario()
    >>> sc.n_steps, sc.obstacle_center, round(sc.t_in, 3)
    (1001, (2.1, 3.5), 0.333)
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
        _positive(self.duration, "duration")
        _positive(self.dt, "dt")
        if self.dt > self.duration:
            raise ValueError(f"dt ({self.dt} s) must not exceed duration ({self.duration} s)")
        for name in ("t_in", "t_out", "obstacle_radius"):
            _positive(getattr(self, name), name, allow_zero=(name == "obstacle_radius"))
        _finite(self.clearance_limit, "clearance_limit")
        if self.clearance_limit <= 0:
            raise ValueError(f"clearance_limit must be > 0 m, got {self.clearance_limit}")
        _finite(self.q_A0, "q_A0")
        _finite(self.v_A, "v_A")
        if self.elbow not in ("up", "down"):
            raise ValueError(f"elbow must be 'up' or 'down', got {self.elbow!r}")
        if self.differentiation not in ("central", "backward"):
            raise ValueError(f"differentiation must be 'central' or 'backward', "
                             f"got {self.differentiation!r}")
        if self.output_end not in ("exit", "matched"):
            raise ValueError(f"output_end must be 'exit' or 'matched', got {self.output_end!r}")
        if self.trigger not in TRIGGERS:
            raise ValueError(f"trigger must be 'limit' or 'anticipate', got {self.trigger!r}")
        object.__setattr__(self, "links", _tuple(self.links, 3, "links"))
        if min(self.links) <= 0:
            raise ValueError(f"links must be positive lengths in m, got {list(self.links)}")
        object.__setattr__(self, "obstacle_center", _tuple(self.obstacle_center, 2,
                                                           "obstacle_center"))

    @property
    def n_steps(self) -> int:
        """Number of samples ``round(duration / dt) + 1`` (t = 0 included)."""
        return int(math.floor(self.duration / self.dt + 1e-9)) + 1

    def replace(self, **changes) -> Scenario:
        """A copy with some fields replaced (``trajectory`` may be a dict of its fields).

        Like :func:`dataclasses.replace`, and the new values are validated the same way.

        Examples
        --------
        >>> Scenario().replace(dt=0.002).n_steps
        501
        """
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


def _finite(x, name):
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise ValueError(f"{name} must be a finite number, got {x!r}")


def _positive(x, name, allow_zero=False):
    _finite(x, name)
    if x < 0 or (x == 0 and not allow_zero):
        raise ValueError(f"{name} must be {'>= 0' if allow_zero else '> 0'}, got {x!r}")


def _tuple(v, n, name):
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise ValueError(f"{name} must be a list of {n} numbers, got {v!r}")
    for x in v:
        _finite(x, name)
    return tuple(float(x) for x in v)


_TRAJ_KEYS = {"center", "semi_axes", "rate", "phi0", "phi_amp"}
_TYPES = {"duration": float, "dt": float, "links": list, "obstacle_center": list,
          "obstacle_radius": float, "clearance_limit": float, "t_in": float, "t_out": float,
          "q_A0": float, "v_A": float, "elbow": str, "trajectory": dict,
          "differentiation": str, "output_end": str, "trigger": str}


def _trajectory_fields(d: dict) -> dict:
    unknown = set(d) - _TRAJ_KEYS
    if unknown:
        raise ValueError(f"unknown trajectory key(s) {sorted(unknown)}; allowed: "
                         f"{sorted(_TRAJ_KEYS)}")
    out = {}
    for k, v in d.items():
        if k in ("center", "semi_axes"):
            out[k] = _tuple(v, 2, f"trajectory.{k}")
        else:
            _finite(v, f"trajectory.{k}")
            out[k] = float(v)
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
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise ValueError(f"scenario file not found: {path}") from None
        except OSError as e:
            raise ValueError(f"cannot read scenario file {path}: {e.strerror}") from None
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise ValueError(f"scenario file {path} is not valid JSON: {e.msg} at line "
                             f"{e.lineno} column {e.colno}") from None
    elif isinstance(source, dict):
        data = source
    else:
        raise ValueError(f"a scenario is a JSON file path or a dict, got {type(source).__name__}")
    if not isinstance(data, dict):
        raise ValueError(f"a scenario must be a JSON object, got {type(data).__name__}")
    unknown = set(data) - set(_TYPES)
    if unknown:
        raise ValueError(f"unknown scenario key(s) {sorted(unknown)}; allowed: {sorted(_TYPES)}")
    kwargs = {}
    for k, v in data.items():
        want = _TYPES[k]
        if want is float:
            _finite(v, k)
            kwargs[k] = float(v)
        elif want is str:
            if not isinstance(v, str):
                raise ValueError(f"{k} must be a string, got {v!r}")
            kwargs[k] = v
        elif want is list:
            kwargs[k] = v  # checked by Scenario
        elif want is dict:
            if not isinstance(v, dict):
                raise ValueError(f"{k} must be an object, got {v!r}")
            kwargs[k] = Trajectory(**_trajectory_fields(v))
    return Scenario(**kwargs)


PAPER_DEFAULTS.update(Scenario().to_dict())
