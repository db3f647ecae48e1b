"""Test and benchmark data in one place: a simulated trial's frames, an exact frame comparison, and a stored
trial row to record them against."""

from __future__ import annotations

import math

import numpy as np
from sqlmodel import Session, func, select

from controller import Command, Debug, Event, Frame, HumanState, Observation, Phase, PoseSample, RobotState
from db.models import Participant, Study, Trial
from server.study import complete_step, finish_trial, prepare_trial, record_consent, start_trial

MOCAP_HZ = 120
CONTROL_HZ = 20


def consent_for(study: Study, *, agreed: bool = True, publish: bool = True, video: bool = False) -> dict:
    """What a tablet sends back for ``study``'s consent form (its version and hash) with these choices."""
    return {
        "form_version": study.consent_form_version,
        "form_sha256": study.consent_form_sha256,
        "agreed": agreed,
        "video_opt_in": video,
        "publish_opt_in": publish,
    }


def through_instructions(
    session: Session, study: Study, participant_id: int, *, publish: bool = True, actor: str = "experimenter"
) -> None:
    """The participant consents on the tablet (``consent_for(study, publish=publish)``) and ``actor`` marks
    the instructions read."""
    record_consent(session, participant_id, consent_for(study, publish=publish), actor="tablet")
    complete_step(session, participant_id, "instructions", actor=actor)


def run_trial(session: Session, participant_id: int, *, during=None, actor: str = "experimenter") -> Trial:
    """Prepare, start and finish the participant's next trial; ``during(trial)`` runs while it runs."""
    trial = prepare_trial(session, participant_id, actor=actor)
    start_trial(session, trial.id, actor=actor)
    if during is not None:
        during(trial)
    return finish_trial(session, trial.id, actor=actor)


def simulated_trial_frames(
    seconds: float = 80.0, *, n_rollouts: int = 10, horizon: int = 10, humans: int = 1, seed: int = 0
) -> list[Frame]:
    """Frames of a hallway trial: the robot and ``humans`` walkers pass each other back and forth.

    Per 20 Hz tick: 6 mocap samples per agent (120 Hz), a plan of ``horizon + 1`` states, the
    ``n_rollouts`` cheapest rollouts, a belief over two passing-side intents and events at traversal
    boundaries, so every field of ``Frame`` carries data (a few ticks have no debug, as at start-up).
    """
    rng = np.random.default_rng(seed)
    per_tick = MOCAP_HZ // CONTROL_HZ
    frames: list[Frame] = []
    for tick in range(int(seconds * CONTROL_HZ)):
        t = tick / CONTROL_HZ
        phase = 2 * math.pi * t / 16.0
        robot = RobotState(0.3 * math.sin(phase), 1.5 * math.cos(phase), math.pi / 2, 0.33, 0.05 * math.cos(phase))
        people = tuple(
            HumanState(
                f"human_{k + 1}",
                -0.4 * math.sin(phase),
                -2.5 * math.cos(phase + k),
                -math.pi / 2,
                0.01 * k,
                -1.1 * math.sin(phase),
                age=0.004,
            )
            for k in range(humans)
        )
        agents = [("robot", robot.x, robot.y, robot.yaw)] + [(h.id, h.x, h.y, h.yaw) for h in people]
        samples = tuple(
            PoseSample(t - (per_tick - j - 1) / MOCAP_HZ, agent, x + 1e-3 * j, y - 1e-3 * j, yaw)
            for j in range(per_tick)
            for agent, x, y, yaw in agents
        )
        belief = rng.dirichlet([1.0, 1.0])
        traversal = int(t // 13)
        boundary = tick > 0 and int((tick - 1) / CONTROL_HZ // 13) != traversal
        events = (Event(t, "traversal_start", {"traversal": traversal, "direction": "+y"}),) if boundary else ()
        debug = Debug(
            strategy="DPL",
            phase=Phase.DRIVING if tick % 260 < 240 else Phase.TURNING,
            traversal=traversal,
            intent_names=("left", "right"),
            intents=np.array([[-0.5, 1.5], [0.5, 1.5]]),
            g_star=int(belief.argmax()),
            belief=belief,
            passing_side="left" if belief[0] > 0.5 else "right",
            lane="left" if belief[0] > 0.5 else None,
            cost_breakdown={"goal": float(rng.random()), "walls": float(rng.random()), "legibility": -1.5},
            plan=rng.normal(size=(horizon + 1, 3)),
            rollouts=rng.normal(size=(n_rollouts, horizon + 1, 3)),
            rollout_costs=np.sort(rng.random(n_rollouts)),
            events=("intent_switch",) if tick % 97 == 5 else (),
            solve_ms=float(rng.uniform(4, 9)),
        )
        observation = Observation(t, robot, people, robot_age=0.003)
        command = Command(0.33, 0.05 * math.cos(phase))
        frames.append(
            Frame(
                tick,
                t,
                observation,
                command,
                None if tick % 400 == 0 else debug,
                events,
                samples,
                latency_ms=float(rng.uniform(1, 3)),
            )
        )
    return frames


def assert_frames_equal(left: list[Frame], right: list[Frame]) -> None:
    """Field-by-field equality of frame lists, arrays compared exactly (dtype, shape and values)."""
    assert len(left) == len(right)
    for a, b in zip(left, right, strict=True):
        assert (a.tick, a.t, a.latency_ms, a.command, a.observation) == (
            b.tick,
            b.t,
            b.latency_ms,
            b.command,
            b.observation,
        )
        assert (a.events, a.pose_samples) == (b.events, b.pose_samples)
        assert (a.debug is None) == (b.debug is None)
        if a.debug is None:
            continue
        for name, value in vars(a.debug).items():
            other = getattr(b.debug, name)
            if isinstance(value, np.ndarray):
                assert value.dtype == other.dtype and value.shape == other.shape, name
                assert np.array_equal(value, other), name
            else:
                assert value == other and type(value) is type(other), name


def stored_study(session: Session, conditions: tuple[str, ...] = ("DPL",)) -> Study:
    """Store a study with the given condition codes and no instruments, to hang synthetic trials on."""
    study = Study(
        name="synthetic",
        conditions=[{"code": code, "label": "", "preset": {}} for code in conditions],
        instruments=[],
        practice_preset={},
        consent_form_text="form",
        consent_form_sha256="0" * 64,
        consent_form_version="1",
    )
    session.add(study)
    session.commit()
    return study


def stored_trial(session: Session, *, seed: int = 0, status: str | None = None) -> int:
    """Store one DPL trial of a new participant (P001, P002, ...) in the database's study, made if absent."""
    study = session.exec(select(Study)).first() or stored_study(session)
    enrolled = session.exec(select(func.count()).select_from(Participant).where(Participant.study_id == study.id)).one()
    participant = Participant(
        study_id=study.id, code=f"P{enrolled + 1:03d}", counterbalance_row=0, condition_order=["DPL"]
    )
    session.add(participant)
    session.commit()
    trial = Trial(participant_id=participant.id, index=1, condition="DPL", controller_config={}, seed=seed)
    if status is not None:
        trial.status = status
    session.add(trial)
    session.commit()
    return trial.id
