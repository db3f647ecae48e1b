"""Every choice the trajectory measures depend on, in one frozen dataclass with the defaults used."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from analysis.kinematics import check_nonnegative, check_positive
from analysis.measures import _COUNTERFACTUALS, _TIME_NORMALIZATIONS, COMBINED_RADIUS
from analysis.velocity import VelocityEstimator

__all__ = ["D0_SENSITIVITY", "DC_SENSITIVITY", "MeasureParams"]

#: The comfort thresholds d_c (m) over which the paper checked its conflict-resolution ranking.
DC_SENSITIVITY = (0.6, 0.7, 0.8, 0.9, 1.0)
#: Offsets (m) of the combined radius d0 at which R_robot is also reported (d0 - 0.1, d0 + 0.1).
D0_SENSITIVITY = (-0.1, 0.1)

# The velocity estimator's settings a MeasureParams carries (its field -> the estimator's), defaults and all.
_VELOCITY = VelocityEstimator()
_VELOCITY_FIELDS = {
    "velocity_method": "method",
    "velocity_window_s": "window_s",
    "velocity_cutoff_hz": "cutoff_hz",
    "velocity_accel_psd": "accel_psd",
    "velocity_noise_m": "noise_m",
    "jump_m": "jump_m",
}

_FRAMES = ("travel", "yaw")
_CONVENTIONS = ("right", "left")


@dataclass(frozen=True)
class MeasureParams:
    """Every choice the measures depend on, with the defaults used where the paper leaves it open.

    Parameters
    ----------
    d0 : float, default 0.45
        Combined radius (m) in the conflict ``max(0, 1 - MPD/d0)``: robot 0.2 + human 0.25.
    d_c : float, default 0.8
        Comfort threshold (m) of the headline conflict-resolution time (paper: 0.8 m after Neggers
        et al. 2022). The values at every ``DC_SENSITIVITY`` threshold are reported as well.
    common_rate_hz : float, default 20.0
        Rate (Hz) of the common time grid on which robot and human are paired. 20 Hz is the
        controller rate, so the paper's "steps" are controller steps.
    smoothing_window_s, smoothing_polyorder : float, int, default 0.5, 2
        Savitzky-Golay smoothing of each stream for Human PI, Human/robot AA, speed and path length
        (the paper's path measures need accelerations; the interaction measures do not use it).
    velocity_method : {"butterworth", "savgol", "rts", "central"}, default "butterworth"
        Velocity estimator of the interaction measures (MPD, conflict-resolution time, R_robot,
        engagement, segmentation); chosen on simulated motion capture, see ``docs/analysis.md``.
    velocity_window_s, velocity_cutoff_hz : float, default 0.25, 4.0
        Window of ``"savgol"`` (s) and cut-off of ``"butterworth"`` (Hz).
    velocity_accel_psd, velocity_noise_m : float, default 0.05, 0.002
        ``"rts"``: white-acceleration spectral density (m^2/s^3) and position noise (m).
    jump_m : float, default 0.05
        A sample this far (m) from the running median of its 0.25 s neighbourhood is a marker jump
        and is dropped before the velocity estimate (0 keeps every sample).
    min_speed : float, default 0.2
        Speed (m/s) below which a sample's heading is ignored in Human PI and which separates walking
        from standing in the mean walking speed.
    walk_speed, walk_hold_s : float, default 0.3, 0.2
        The encounter starts when the human's speed reaches ``walk_speed`` (m/s) and stays there for
        ``walk_hold_s`` (s); the go signal stays an event (``t_go``). ``walk_speed = 0`` starts at
        the go signal.
    pass_margin : float, default 1.0
        Along-axis distance (m) the agents must be past each other for an encounter to end.
    arrive_tol : float, default 0.05
        An agent has arrived at its far end at the first sample within this distance (m, along the
        hallway axis) of its largest progress in the traversal window.
    responsibility_counterfactual : {"one_sided", "shapley"}, default "one_sided"
        See :func:`analysis.measures.responsibility_contributions`.
    responsibility_time_normalization : {"linear", "none"}, default "linear"
        Time normalisation of the conflict; see :func:`analysis.measures.responsibility_contributions`.
    responsibility_horizon_s : float, default 5.0
        Time to closest approach (s) from which a predicted conflict starts to count (``"linear"``;
        the source's normalisation parameters could not be read, see ``docs/analysis.md``).
    responsibility_step_s : float, default 0.05
        Step (s) of the counterfactual "kept its previous velocity": the common grid is subsampled
        to this step (rounded to whole grid samples, at least one).
    lateral_onset_m : float, default 0.1
        Lateral deviation (m) from its position at the encounter start that counts as an agent's
        lateral move (who moved first and when).
    side_frame : {"travel", "yaw"}, default "travel"
        The heading that defines an agent's own left/right for the passing side.
    convention : {"right", "left"}, default "right"
        The passing-side convention (keep right).
    """

    d0: float = COMBINED_RADIUS
    d_c: float = 0.8
    common_rate_hz: float = 20.0
    smoothing_window_s: float = 0.5
    smoothing_polyorder: int = 2
    velocity_method: str = _VELOCITY.method
    velocity_window_s: float = _VELOCITY.window_s
    velocity_cutoff_hz: float = _VELOCITY.cutoff_hz
    velocity_accel_psd: float = _VELOCITY.accel_psd
    velocity_noise_m: float = _VELOCITY.noise_m
    jump_m: float = _VELOCITY.jump_m
    min_speed: float = 0.2
    walk_speed: float = 0.3
    walk_hold_s: float = 0.2
    pass_margin: float = 1.0
    arrive_tol: float = 0.05
    responsibility_counterfactual: str = "one_sided"
    responsibility_time_normalization: str = "linear"
    responsibility_horizon_s: float = 5.0
    responsibility_step_s: float = 0.05
    lateral_onset_m: float = 0.1
    side_frame: str = "travel"
    convention: str = "right"

    def __post_init__(self) -> None:
        for name in (
            "d0",
            "d_c",
            "common_rate_hz",
            "smoothing_window_s",
            "responsibility_step_s",
            "responsibility_horizon_s",
            "lateral_onset_m",
        ):
            check_positive(name, getattr(self, name))
        for name in ("min_speed", "pass_margin", "arrive_tol", "walk_speed", "walk_hold_s"):
            check_nonnegative(name, getattr(self, name))
        if self.d0 + min(D0_SENSITIVITY) <= 0.0:
            raise ValueError(f"d0 must be > {-min(D0_SENSITIVITY)} so that every d0 sensitivity level is > 0")
        order = self.smoothing_polyorder
        if isinstance(order, bool) or int(order) != order or order < 2:
            raise ValueError(f"smoothing_polyorder must be an integer >= 2, got {order!r}")
        for name, allowed in (
            ("responsibility_counterfactual", _COUNTERFACTUALS),
            ("responsibility_time_normalization", _TIME_NORMALIZATIONS),
            ("side_frame", _FRAMES),
            ("convention", _CONVENTIONS),
        ):
            if getattr(self, name) not in allowed:
                raise ValueError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        _ = self.velocity_estimator  # validates the velocity fields, naming them

    @property
    def velocity_estimator(self) -> VelocityEstimator:
        try:
            return VelocityEstimator(**{name: getattr(self, field) for field, name in _VELOCITY_FIELDS.items()})
        except ValueError as error:
            raise ValueError(f"velocity_{error}" if not str(error).startswith("jump") else str(error)) from None

    def to_dict(self) -> dict[str, float | int | str]:
        return asdict(self)
