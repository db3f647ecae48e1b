"""The paper's trajectory measures as pure functions over arrays.

Robot-minus-human conventions follow the paper ("Exploratory Analysis", Study 1): with robot state
``s^r_t`` and human state ``s^i_t``, ``dp_t = p^r_t - p^i_t`` and ``dv_t = v^r_t - v^i_t``. Positions
are (N, 2) arrays in metres, velocities (N, 2) in m/s, times (N,) in seconds, world frame per
DESIGN.md (hallway axis +y, lateral x, left lane x < 0).
"""

from __future__ import annotations

import numpy as np

from analysis.kinematics import (
    check_nonnegative,
    check_points,
    check_positive,
    check_times,
    path_length,
    smooth_kinematics,
    wrap_angle,
)

__all__ = [
    "COMBINED_RADIUS",
    "CONTRIBUTORS",
    "average_acceleration",
    "conflict_intensity",
    "conflict_resolution_time",
    "first_lateral_mover",
    "lateral_onset",
    "minimal_predicted_distance",
    "minimum_separation",
    "passing_sides",
    "path_irregularity",
    "responsibility_contributions",
    "responsibility_engagement",
    "robot_responsibility",
    "time_to_closest_approach",
    "time_to_traverse",
]

#: Robot disc radius 0.2 m (Stretch 2 footprint) + human disc radius 0.25 m.
COMBINED_RADIUS = 0.45

_COUNTERFACTUALS = ("one_sided", "shapley")
_SIDES = ("left", "right")


def _streams(robot_xy, robot_v, human_xy, human_v, n: int | None = None) -> tuple[np.ndarray, ...]:
    """The four (N, 2) streams as arrays, of ``n`` rows each (default: as many as ``robot_xy``)."""
    pr = check_points("robot_xy", robot_xy, n)
    n = pr.shape[0]
    vr = check_points("robot_v", robot_v, n)
    ph = check_points("human_xy", human_xy, n)
    vh = check_points("human_v", human_v, n)
    return pr, vr, ph, vh


def _pair(robot_xy, robot_v, human_xy, human_v) -> tuple[np.ndarray, np.ndarray]:
    pr, vr, ph, vh = _streams(robot_xy, robot_v, human_xy, human_v)
    return pr - ph, vr - vh


def _tau_mpd(dp: np.ndarray, dv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """tau_t and MPD_t for relative positions/velocities of shape (N, 2)."""
    dv2 = np.einsum("ij,ij->i", dv, dv)
    num = -np.einsum("ij,ij->i", dp, dv)
    tau = np.zeros_like(dv2)
    moving = dv2 > 0.0
    tau[moving] = np.maximum(0.0, num[moving] / dv2[moving])
    closest = dp + tau[:, None] * dv
    return tau, np.hypot(closest[:, 0], closest[:, 1])


def time_to_closest_approach(robot_xy, robot_v, human_xy, human_v) -> np.ndarray:
    r"""Predicted time until the robot and human are closest if both keep their velocities.

    Parameters
    ----------
    robot_xy, robot_v, human_xy, human_v : array_like, shape (N, 2)
        Positions (m) and velocities (m/s) of the two agents at the same N times.

    Returns
    -------
    ndarray, shape (N,)
        ``tau_t`` in seconds (0 when the agents are already moving apart or have equal velocities).

    Notes
    -----
    .. math:: \tau_t = \max\left(0, -\frac{\langle \Delta p_t, \Delta v_t\rangle}
              {\lVert \Delta v_t \rVert^2}\right)

    with ``dp = p^r - p^i`` and ``dv = v^r - v^i``; ``tau_t = 0`` when ``dv_t = 0``.

    References
    ----------
    Olivier, A.-H., Marin, A., Cretual, A., & Pettre, J. (2012). Minimal predicted distance: A common
    metric for collision avoidance during pairwise interactions between walkers. Gait & Posture,
    36(3), 399-404.
    """
    return _tau_mpd(*_pair(robot_xy, robot_v, human_xy, human_v))[0]


def minimal_predicted_distance(robot_xy, robot_v, human_xy, human_v) -> np.ndarray:
    r"""Minimal predicted distance (MPD): the closest the agents would get at constant velocity.

    Parameters
    ----------
    robot_xy, robot_v, human_xy, human_v : array_like, shape (N, 2)
        Positions (m) and velocities (m/s) of the two agents at the same N times.

    Returns
    -------
    ndarray, shape (N,)
        ``MPD_t`` in metres (centre to centre).

    Notes
    -----
    .. math:: \mathrm{MPD}_t = \lVert \Delta p_t + \tau_t \Delta v_t \rVert

    with :math:`\tau_t` from :func:`time_to_closest_approach`. Two agents heading straight at each
    other have MPD 0; once they have passed (``tau_t = 0``) MPD equals their current distance.

    References
    ----------
    Olivier, A.-H., Marin, A., Cretual, A., & Pettre, J. (2012). Minimal predicted distance: A common
    metric for collision avoidance during pairwise interactions between walkers. Gait & Posture,
    36(3), 399-404.
    """
    return _tau_mpd(*_pair(robot_xy, robot_v, human_xy, human_v))[1]


def conflict_intensity(mpd, *, d0: float = COMBINED_RADIUS) -> np.ndarray:
    r"""Conflict ``C_t = max(0, 1 - MPD_t / d0)``.

    Parameters
    ----------
    mpd : array_like, shape (N,)
        Minimal predicted distance (m).
    d0 : float, default 0.45
        Combined radius of the two agents (m): robot 0.2 + human 0.25.

    Returns
    -------
    ndarray, shape (N,)
        In ``[0, 1]``: 1 for a head-on collision course, 0 once the predicted clearance is at least
        ``d0``.

    Notes
    -----
    .. math:: C_t = \max\left(0, 1 - \mathrm{MPD}_t / d_0\right)

    This is the per-step conflict of the seed paper's R_robot (Study 1, "Exploratory Analysis"), the
    "conflict potential" ``max(0, 1 - pDCE/(r1 + r2))`` of secondary descriptions of Probst et al.
    (pDCE, the predicted distance at closest encounter, is MPD). It is not the scalar "conflict
    intensity" metric of Wenzel & Probst (2025), which a secondary summary describes as the area under
    this curve. See ``docs/analysis.md`` for what of the sources could be read.

    References
    ----------
    Probst, M., Wenzel, R., & Dasi, M. (2025). Responsibility and Engagement: Evaluating interactions
    in social robot navigation. arXiv:2509.12890.
    """
    d0 = check_positive("d0", d0)
    m = np.asarray(mpd, dtype=float)
    if m.ndim != 1:
        raise ValueError(f"mpd must be a 1-D array, got shape {m.shape}")
    return np.maximum(0.0, 1.0 - m / d0)


def conflict_resolution_time(t, mpd, *, t_c: float, d_c: float = 0.8, t_start: float | None = None) -> float:
    r"""Conflict-resolution time ``t_c - t*``: how long before closest approach the clearance was settled.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s).
    mpd : array_like, shape (N,)
        Minimal predicted distance at ``t`` (m), see :func:`minimal_predicted_distance`.
    t_c : float
        Time of closest approach (s); the last sample at or before ``t_c`` is used.
    d_c : float, default 0.8
        Comfort threshold (m), a comfortable centre-to-centre passing distance (Neggers et al. 2022).
    t_start : float, optional
        Start of the search (s), e.g. the go signal; defaults to ``t[0]``.

    Returns
    -------
    float
        ``t_c - t*`` in seconds; 0 when ``MPD < d_c`` at ``t_c``.

    Notes
    -----
    .. math:: t^* = \min\{ t \le t_c : \mathrm{MPD}_{t'} \ge d_c \;\forall t' \in [t, t_c] \}

    computed on the sampled steps in ``[t_start, t_c]``: ``t*`` is the step after the last one with
    ``MPD < d_c``. If MPD stays at or above ``d_c`` over the whole search window, ``t*`` is its first
    step, so the value is censored at ``t_c - t_start``. Resolution is one sample interval.

    References
    ----------
    Olivier, A.-H., et al. (2012). Minimal predicted distance. Gait & Posture, 36(3), 399-404.
    Vassallo, C., et al. (2017). How do walkers avoid a mobile robot crossing their way? Gait & Posture,
    51, 97-103.
    Neggers, M. M. E., et al. (2022). The effect of robot speed on comfortable passing distances.
    Frontiers in Robotics and AI, 9.
    """
    t = check_times("t", t, min_len=1)
    m = np.asarray(mpd, dtype=float)
    if m.shape != t.shape:
        raise ValueError(f"mpd must have shape {t.shape} to match t, got {m.shape}")
    d_c = check_positive("d_c", d_c)
    t_c = float(t_c)
    start = t[0] if t_start is None else float(t_start)
    if not (np.isfinite(t_c) and t[0] <= t_c <= t[-1]):
        raise ValueError(f"t_c must lie in [{t[0]}, {t[-1]}], got {t_c!r}")
    if not (np.isfinite(start) and start <= t_c):
        raise ValueError(f"t_start must be finite and <= t_c = {t_c}, got {t_start!r}")
    i0 = int(np.searchsorted(t, start, side="left"))
    ic = int(np.searchsorted(t, t_c, side="right")) - 1
    return _crt_index(t, m, i0, ic, d_c)


def _crt_index(t: np.ndarray, mpd: np.ndarray, i0: int, ic: int, d_c: float) -> float:
    if ic < i0 or not mpd[ic] >= d_c:
        return 0.0
    below = np.flatnonzero(~(mpd[i0 : ic + 1] >= d_c))
    i_star = i0 if below.size == 0 else i0 + int(below[-1]) + 1
    return float(t[ic] - t[i_star])


_TIME_NORMALIZATIONS = ("linear", "none")


def responsibility_contributions(
    t,
    robot_xy,
    robot_v,
    human_xy,
    human_v,
    *,
    d0: float = COMBINED_RADIUS,
    counterfactual: str = "one_sided",
    time_normalization: str = "linear",
    horizon_s: float = 5.0,
) -> dict[str, np.ndarray]:
    r"""Per-step conflict and how the robot, the human and the passage of time changed it.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s); the steps are consecutive samples.
    robot_xy, robot_v, human_xy, human_v : array_like, shape (N, 2)
        Positions (m) and velocities (m/s).
    d0 : float, default 0.45
        Combined radius (m): robot 0.2 + human 0.25.
    counterfactual : {"one_sided", "shapley"}, default "one_sided"
        ``"one_sided"`` (the seed paper's wording): the agent's contribution is the conflict as it is
        minus the conflict had that agent alone kept its previous velocity. ``"shapley"`` averages
        over whether the other agent's change is applied too, so the two contributions add up
        exactly to the change the agents caused together.
    time_normalization : {"linear", "none"}, default "linear"
        ``"linear"``: the conflict is weighted by ``N = max(0, 1 - tau/horizon_s)``, so a predicted
        conflict builds up as the closest approach nears. Probst et al. (2025) introduce a time
        normalisation that models this build-up; its equation could not be read, so the linear form
        and ``horizon_s`` are this project's choice (``docs/analysis.md``). ``"none"``: the
        unweighted conflict, as in the seed paper's description.
    horizon_s : float, default 5.0
        Time to closest approach (s) beyond which a predicted conflict does not count yet.

    Returns
    -------
    dict
        ``"conflict"`` (N,): ``C_k``; ``"robot"``, ``"human"``, ``"time"`` (N-1,): each one's change of
        the conflict over step ``k-1 -> k`` (negative = lowered it); ``"unattributed"`` (N-1,): the
        rest of ``C_k - C_{k-1}`` (non-zero only with ``"one_sided"``, when both agents change at once).

    Notes
    -----
    Write :math:`C^{ab}_k` for the conflict after step ``k`` had the robot moved over the step with
    its velocity of step ``a`` and the human with that of step ``b`` (an agent that keeps its previous
    velocity is at :math:`p_{k-1} + v_{k-1}\Delta t_k`), so :math:`C_k = C^{kk}_k`. Then

    .. math:: CC^r_k = C^{kk}_k - C^{k-1,k}_k,\quad CC^i_k = C^{kk}_k - C^{k,k-1}_k,\quad
              CC^\text{time}_k = C^{k-1,k-1}_k - C_{k-1}

    ``CC^time`` is what the conflict did while neither agent changed its velocity: with constant
    velocities MPD stays put before the closest approach, so it is the build-up of the time
    normalisation as ``tau`` shrinks, and after the closest approach the fall of the conflict as the
    agents separate. With ``"shapley"`` :math:`CC^r_k = \tfrac12[(C^{k,k-1}_k - C^{k-1,k-1}_k) +
    (C^{kk}_k - C^{k-1,k}_k)]` (the human's symmetric) and the three add up to :math:`C_k - C_{k-1}`.

    References
    ----------
    Wenzel, R., & Probst, M. (2025). Spotting the unfriendly robot: Towards better metrics for
    interactions. arXiv:2509.12912. Probst, M., Wenzel, R., & Dasi, M. (2025). Responsibility and
    Engagement: Evaluating interactions in social robot navigation. arXiv:2509.12890.
    """
    t = check_times("t", t)
    pr, vr, ph, vh = _streams(robot_xy, robot_v, human_xy, human_v, t.shape[0])
    d0 = check_positive("d0", d0)
    horizon_s = check_positive("horizon_s", horizon_s)
    if counterfactual not in _COUNTERFACTUALS:
        raise ValueError(f"counterfactual must be one of {_COUNTERFACTUALS}, got {counterfactual!r}")
    if time_normalization not in _TIME_NORMALIZATIONS:
        raise ValueError(f"time_normalization must be one of {_TIME_NORMALIZATIONS}, got {time_normalization!r}")
    return _contributions(t, pr, vr, ph, vh, d0, counterfactual, time_normalization, horizon_s)


def _contributions(t, pr, vr, ph, vh, d0, counterfactual, time_normalization, horizon_s) -> dict[str, np.ndarray]:
    return _attribute(_counterfactual_states(t, pr, vr, ph, vh), d0, counterfactual, time_normalization, horizon_s)


def _counterfactual_states(t, pr, vr, ph, vh) -> tuple[np.ndarray, np.ndarray, int]:
    """tau and MPD of the recorded states (N) and of the robot-kept, human-kept and both-kept
    counterfactuals (N-1 each), stacked in that order; they do not depend on d0."""
    n = t.shape[0]
    dt = np.diff(t)[:, None]
    r_kept = pr[:-1] + vr[:-1] * dt  # where each agent would be had it kept its previous velocity
    h_kept = ph[:-1] + vh[:-1] * dt
    dp = np.concatenate([pr - ph, r_kept - ph[1:], pr[1:] - h_kept, r_kept - h_kept])
    dv = np.concatenate([vr - vh, vr[:-1] - vh[1:], vr[1:] - vh[:-1], vr[:-1] - vh[:-1]])
    tau, mpd = _tau_mpd(dp, dv)
    return tau, mpd, n


def _attribute(states, d0, counterfactual, time_normalization, horizon_s) -> dict[str, np.ndarray]:
    tau, mpd, n = states
    c = np.maximum(0.0, 1.0 - mpd / d0)
    if time_normalization == "linear":
        c = c * np.maximum(0.0, 1.0 - tau / horizon_s)
    conflict = c[:n]
    robot_kept, human_kept, both_kept = c[n : 2 * n - 1], c[2 * n - 1 : 3 * n - 2], c[3 * n - 2 :]
    new = conflict[1:]
    if counterfactual == "one_sided":
        robot, human = new - robot_kept, new - human_kept
    else:
        robot = 0.5 * ((human_kept - both_kept) + (new - robot_kept))
        human = 0.5 * ((robot_kept - both_kept) + (new - human_kept))
    time = both_kept - conflict[:-1]
    rest = np.diff(conflict) - robot - human - time
    return {"conflict": conflict, "robot": robot, "human": human, "time": time, "unattributed": rest}


#: The contributors a conflict change is attributed to, in output order.
CONTRIBUTORS = ("robot", "human", "time")


def responsibility_engagement(contributions: dict[str, np.ndarray]) -> dict[str, object]:
    r"""Responsibility and Engagement shares from per-step contributions.

    Parameters
    ----------
    contributions : dict
        As returned by :func:`responsibility_contributions`.

    Returns
    -------
    dict
        ``responsibility`` and ``engagement``: ``{"robot", "human", "time"}`` shares in [0, 1] that sum
        to 1 (NaN when there is nothing to share); ``conflict_reduction`` and ``conflict_increase``: the
        totals shared; ``no_conflict``: the conflict was 0 at every step.

    Notes
    -----
    With the contributions :math:`CC^x_k` of :func:`responsibility_contributions` and
    :math:`x^\pm = \max(0, \pm x)`:

    .. math:: R_x = \frac{\sum_k CC^{x-}_k}{\sum_{y} \sum_k CC^{y-}_k},\qquad
              E_x = \frac{\sum_k CC^{x+}_k}{\sum_{y} \sum_k CC^{y+}_k},\qquad
              x, y \in \{\text{robot}, \text{human}, \text{time}\}

    Responsibility is each one's share of lowering the conflict, Engagement its share of raising it;
    the sums over steps are the integrals over time of the contribution rates. The normaliser (every
    contributor's decreases, "time" included, so the three shares sum to 1) follows secondary
    descriptions of Probst et al. (2025); their equations could not be read (``docs/analysis.md``).

    References
    ----------
    Probst, M., Wenzel, R., & Dasi, M. (2025). Responsibility and Engagement: Evaluating interactions
    in social robot navigation. arXiv:2509.12890.
    """
    lowered = {x: float(np.maximum(0.0, -contributions[x]).sum()) for x in CONTRIBUTORS}
    raised = {x: float(np.maximum(0.0, contributions[x]).sum()) for x in CONTRIBUTORS}
    total_low, total_high = sum(lowered.values()), sum(raised.values())
    nan = float("nan")
    return {
        "responsibility": {x: (v / total_low if total_low > 0.0 else nan) for x, v in lowered.items()},
        "engagement": {x: (v / total_high if total_high > 0.0 else nan) for x, v in raised.items()},
        "conflict_reduction": total_low,
        "conflict_increase": total_high,
        "no_conflict": bool(not np.any(contributions["conflict"] > 0.0)),
    }


def robot_responsibility(
    t,
    robot_xy,
    robot_v,
    human_xy,
    human_v,
    *,
    d0: float = COMBINED_RADIUS,
    counterfactual: str = "one_sided",
    time_normalization: str = "linear",
    horizon_s: float = 5.0,
) -> float:
    r"""Robot responsibility ``R_robot``: the robot's share of lowering the conflict, in [0, 1].

    Parameters
    ----------
    t, robot_xy, robot_v, human_xy, human_v, d0, counterfactual, time_normalization, horizon_s
        See :func:`responsibility_contributions`.

    Returns
    -------
    float
        ``R_robot`` of :func:`responsibility_engagement`; NaN when the conflict never fell (in
        particular when no conflict arose, ``MPD >= d0`` throughout, which
        ``responsibility_engagement(...)["no_conflict"]`` tells apart).

    Notes
    -----
    If only the robot changes its velocity, the human's counterfactual is what happened and, before
    the closest approach, time only builds the conflict up, so a robot that alone clears the course
    has ``R_robot = 1``; if only the human does, ``R_robot = 0``.

    References
    ----------
    Probst, M., Wenzel, R., & Dasi, M. (2025). Responsibility and Engagement: Evaluating interactions
    in social robot navigation. arXiv:2509.12890.
    """
    c = responsibility_contributions(
        t,
        robot_xy,
        robot_v,
        human_xy,
        human_v,
        d0=d0,
        counterfactual=counterfactual,
        time_normalization=time_normalization,
        horizon_s=horizon_s,
    )
    return float(responsibility_engagement(c)["responsibility"]["robot"])


def path_irregularity(t, xy, *, goal=None, velocity=None, min_speed: float = 0.2) -> float:
    r"""Human path irregularity (PI): unnecessary turning per unit path length (rad/m).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times of one traversal (s).
    xy : array_like, shape (N, 2)
        Positions (m), ideally smoothed (:func:`~analysis.kinematics.smooth_kinematics`).
    goal : array_like, shape (2,), optional
        The traversal's goal (m); defaults to the last position ``xy[-1]``.
    velocity : array_like, shape (N, 2), optional
        Velocities (m/s); defaults to ``numpy.gradient(xy, t)``.
    min_speed : float, default 0.2
        Samples slower than this (m/s) are ignored for heading: the direction of a standing or
        turning-on-the-spot person is jitter.

    Returns
    -------
    float
        PI in rad/m; NaN when fewer than two samples are fast enough or the path has zero length.

    Notes
    -----
    With headings :math:`\theta_k` of the direction of motion at the K samples faster than
    ``min_speed`` (in order), :math:`p_1` the position at the first of them and :math:`L` the path
    length of the whole traversal:

    .. math:: \mathrm{PI} = \frac{\max\left(0, \sum_{k} |\mathrm{wrap}(\theta_{k+1} - \theta_k)|
              - |\mathrm{wrap}(\angle(g - p_1) - \theta_1)|\right)}{L}

    i.e. total turning minus the turning needed to face the goal from the initial heading. A straight
    walk to the goal has PI 0; the difference is clipped at 0 because unnecessary turning cannot be
    negative (it would be when the walker never fully faces the goal).

    References
    ----------
    Guzzi, J., Giusti, A., & Gambardella, L. M. (2013). Human-friendly robot navigation in dynamic
    environments. Proceedings of the IEEE International Conference on Robotics and Automation (ICRA),
    423-430.
    """
    t = check_times("t", t)
    xy = check_points("xy", xy, t.shape[0])
    min_speed = check_nonnegative("min_speed", min_speed)
    v = np.gradient(xy, t, axis=0) if velocity is None else check_points("velocity", velocity, t.shape[0])
    if goal is None:
        g = xy[-1]
    else:
        g = np.asarray(goal, dtype=float)
        if g.shape != (2,) or not np.all(np.isfinite(g)):
            raise ValueError(f"goal must be a finite (2,) point, got {goal!r}")
    return _path_irregularity(xy, v, g, min_speed)


def _path_irregularity(xy, v, goal, min_speed) -> float:
    moving = np.flatnonzero(np.hypot(v[:, 0], v[:, 1]) >= min_speed)
    length = path_length(xy)
    if moving.size < 2 or length <= 0.0:
        return float("nan")
    theta = np.arctan2(v[moving, 1], v[moving, 0])
    turning = float(np.abs(wrap_angle(np.diff(theta))).sum())
    to_goal = goal - xy[moving[0]]
    needed = abs(wrap_angle(np.arctan2(to_goal[1], to_goal[0]) - theta[0]))
    return max(0.0, turning - needed) / length


def average_acceleration(t, xy, *, window_s: float = 0.5, polyorder: int = 2) -> float:
    r"""Average acceleration (AA): mean magnitude of acceleration over a trajectory (m/s^2).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), e.g. a whole trial.
    xy : array_like, shape (N, 2)
        Raw positions (m).
    window_s : float, default 0.5
        Savitzky-Golay window (s), see :func:`~analysis.kinematics.smooth_kinematics`.
    polyorder : int, default 2
        Savitzky-Golay polynomial order.

    Returns
    -------
    float
        Time average of ``||a(t)||`` over the uniform grid.

    Notes
    -----
    .. math:: \mathrm{AA} = \frac{1}{N} \sum_{k=1}^{N} \lVert \ddot p_k \rVert

    with :math:`\ddot p` the second derivative of the Savitzky-Golay polynomial, so mocap jitter
    (twice-differentiated, it would dominate) is filtered out. The paper computes it for the human
    (Human AA) and reports it for the robot as well; the same function serves both.

    References
    ----------
    Mavrogiannis, C., Hutchinson, A. M., Macdonald, J., Alves-Oliveira, P., & Knepper, R. A. (2019).
    Effects of distinct robot navigation strategies on human behavior in a crowded environment.
    Proceedings of the 14th ACM/IEEE International Conference on Human-Robot Interaction (HRI).
    """
    k = smooth_kinematics(t, xy, window_s=window_s, polyorder=polyorder)
    return float(np.hypot(k.acceleration[:, 0], k.acceleration[:, 1]).mean())


def minimum_separation(robot_xy, human_xy) -> float:
    r"""Smallest centre-to-centre distance between robot and human over paired samples (m).

    Parameters
    ----------
    robot_xy, human_xy : array_like, shape (N, 2)
        Positions at the same N times.

    Returns
    -------
    float
        :math:`\min_t \lVert p^r_t - p^i_t \rVert`. Subtract the combined radius for the gap between
        the discs.
    """
    pr = check_points("robot_xy", robot_xy)
    ph = check_points("human_xy", human_xy, pr.shape[0])
    if pr.shape[0] == 0:
        raise ValueError("robot_xy must hold at least one sample")
    d = pr - ph
    return float(np.hypot(d[:, 0], d[:, 1]).min())


def _side(heading_angle: float, own: np.ndarray, other: np.ndarray) -> str:
    rel = other - own
    cross = np.cos(heading_angle) * rel[1] - np.sin(heading_angle) * rel[0]
    if cross > 0.0:
        return "right"  # the other agent is on my left, so I went by on my right
    if cross < 0.0:
        return "left"
    return "none"


def passing_sides(
    robot_xy, human_xy, *, robot_heading: float, human_heading: float, convention: str = "right"
) -> dict[str, object]:
    r"""Passing side of each agent (own heading frame), its world lane, and convention adherence.

    Parameters
    ----------
    robot_xy, human_xy : array_like, shape (2,)
        Positions at the closest approach ``t_c`` (m).
    robot_heading, human_heading : float
        Each agent's heading (rad, world frame) defining its own left/right; the trial pipeline uses
        the agent's direction of travel along the hallway (+pi/2 for +y, -pi/2 for -y).
    convention : {"right", "left"}, default "right"
        The passing convention (keep right).

    Returns
    -------
    dict
        ``human_side``, ``robot_side``: ``"left"``/``"right"``/``"none"`` - the side of its own path on
        which the agent went by the other (``"right"`` when the other agent was on its left);
        ``human_lane``, ``robot_lane``: ``"left"`` (smaller x, toward x < 0) or ``"right"`` (larger x)
        of the two agents at ``t_c``; ``follows_convention``: both agents passed on the convention side.

    Notes
    -----
    The side of agent A is the sign of :math:`h_A \times (p_B - p_A)` with :math:`h_A` its unit
    heading: positive (B on A's left) means A passed on its right. In a head-on encounter both agents
    report the same side, and keeping right means each passes the other left shoulder to left
    shoulder. Lanes are relative (the midpoint between the agents divides them), which equals the
    world lane x < 0 / x > 0 whenever the agents straddle the centreline.
    """
    if convention not in _SIDES:
        raise ValueError(f"convention must be one of {_SIDES}, got {convention!r}")
    pr = np.asarray(robot_xy, dtype=float)
    ph = np.asarray(human_xy, dtype=float)
    if pr.shape != (2,) or ph.shape != (2,):
        raise ValueError(f"robot_xy and human_xy must be (2,) points, got {pr.shape} and {ph.shape}")
    for name, value in (("robot_heading", robot_heading), ("human_heading", human_heading)):
        if not np.isfinite(value):
            raise ValueError(f"{name} must be finite, got {value!r}")
    human_side = _side(float(human_heading), ph, pr)
    robot_side = _side(float(robot_heading), pr, ph)
    if ph[0] > pr[0]:
        human_lane, robot_lane = "right", "left"
    elif ph[0] < pr[0]:
        human_lane, robot_lane = "left", "right"
    else:
        human_lane = robot_lane = "none"
    return {
        "human_side": human_side,
        "robot_side": robot_side,
        "human_lane": human_lane,
        "robot_lane": robot_lane,
        "follows_convention": bool(human_side == convention and robot_side == convention),
    }


def _arrival_index(y: np.ndarray, arrive_tol: float) -> tuple[int, int]:
    """(index of arrival, direction) for along-axis coordinates ``y`` of one traversal window."""
    direction = 1 if y[-1] >= y[0] else -1
    progress = direction * (y - y[0])
    reached = np.flatnonzero(progress >= progress.max() - arrive_tol)
    return int(reached[0]), direction


def time_to_traverse(
    t, xy, *, t_start: float | None = None, t_end: float | None = None, arrive_tol: float = 0.05
) -> float:
    """Time from the start of a traversal (the go signal) until the agent reaches its far end (s).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s).
    xy : array_like, shape (N, 2)
        Positions (m), ideally smoothed.
    t_start, t_end : float, optional
        The traversal window (s): the go signal and the next go signal (or the end of the data).
        Default: the whole arrays.
    arrive_tol : float, default 0.05
        The agent has arrived at the first sample whose progress along the hallway axis is within
        ``arrive_tol`` (m) of the largest progress in the window, so drifting at the end station does
        not count as travel.

    Returns
    -------
    float
        ``t_arrive - t_start``.

    Notes
    -----
    Progress is ``s (y_t - y_start)`` with ``s = sign(y_end - y_start)`` the direction of travel along
    the hallway axis.
    """
    t = check_times("t", t)
    xy = check_points("xy", xy, t.shape[0])
    arrive_tol = check_nonnegative("arrive_tol", arrive_tol)
    start = t[0] if t_start is None else float(t_start)
    end = t[-1] if t_end is None else float(t_end)
    if not (np.isfinite(start) and np.isfinite(end) and start < end):
        raise ValueError(f"t_start must be < t_end, got t_start={t_start!r}, t_end={t_end!r}")
    i0 = int(np.searchsorted(t, start, side="left"))
    i1 = int(np.searchsorted(t, end, side="right"))
    if i1 - i0 < 2:
        raise ValueError("the window [t_start, t_end] must hold at least 2 samples")
    i_arr, _ = _arrival_index(xy[i0:i1, 1], arrive_tol)
    return float(t[i0 + i_arr] - start)


def lateral_onset(t, x, *, threshold: float = 0.1, t_start: float | None = None, t_end: float | None = None) -> float:
    """Time at which an agent first deviates laterally from where it was at the start (s).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s).
    x : array_like, shape (N,)
        Lateral coordinate (m), world frame (the hallway axis is +y).
    threshold : float, default 0.1
        Deviation (m) that counts as a lateral move: above gait sway (1-3 cm) and tracking jitter.
    t_start, t_end : float, optional
        The window searched, e.g. the encounter's start and closest approach; default the whole array.

    Returns
    -------
    float
        The first sample time in the window with ``|x_t - x_{t_start}| >= threshold``; NaN if none.
    """
    t = check_times("t", t, min_len=1)
    x = np.asarray(x, dtype=float)
    if x.shape != t.shape:
        raise ValueError(f"x must have shape {t.shape} to match t, got {x.shape}")
    threshold = check_positive("threshold", threshold)
    i0 = 0 if t_start is None else int(np.searchsorted(t, float(t_start), side="left"))
    i1 = t.shape[0] if t_end is None else int(np.searchsorted(t, float(t_end), side="right"))
    return _lateral_onset(t, x, i0, i1, threshold)


def _lateral_onset(t: np.ndarray, x: np.ndarray, i0: int, i1: int, threshold: float) -> float:
    if i1 <= i0:
        return float("nan")
    moved = np.flatnonzero(np.abs(x[i0:i1] - x[i0]) >= threshold)
    return float(t[i0 + moved[0]]) if moved.size else float("nan")


def first_lateral_mover(t_robot: float, t_human: float, *, tie_s: float = 0.0) -> str:
    """``"robot"``, ``"human"``, ``"both"`` (within ``tie_s``) or ``"none"`` from two onset times."""
    r, h = np.isfinite(t_robot), np.isfinite(t_human)
    if not (r or h):
        return "none"
    if r and not h:
        return "robot"
    if h and not r:
        return "human"
    if abs(t_robot - t_human) <= tie_s:
        return "both"
    return "robot" if t_robot < t_human else "human"
