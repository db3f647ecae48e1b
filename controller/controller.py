"""The robot-side controller: mission, strategy and MPPI put together behind ``step(observation)``.

``config.profile`` selects the cost: "tuned" adds up this project's critics (a_F J_F + a_L J_L), "paper"
the published implementation's terms (``controller.published``).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict
from typing import Any

import numpy as np
import torch

from controller.config import ControllerConfig
from controller.critics import CRITICS, FUNCTIONAL, Critic, CriticData, build_critic
from controller.dynamics import Trajectories
from controller.hallway import PAPER_HALLWAY, Hallway
from controller.mission import Mission
from controller.mppi import MPPI
from controller.prediction import predict_constant_velocity
from controller.profiles import profile_config
from controller.published import PublishedObjective
from controller.strategies import LANES, STRATEGIES, IntentChoice, Scene, lane_of_side, make_strategy
from controller.types import Command, Debug, HumanState, Observation, Phase
from controller.validation import check_choice


def step_weights(horizon: int) -> torch.Tensor:
    """w_k = (T - k) / (1.5 T), k = 0..T-1: the paper's (10 - k)/15 for T = 10, the same decay otherwise."""
    k = torch.arange(horizon, dtype=torch.float32)
    return (horizon - k) / (1.5 * horizon)


def _float_tensor(values: np.ndarray | None) -> torch.Tensor | None:
    return None if values is None else torch.from_numpy(np.asarray(values, dtype=np.float32))


def _finite(*values: float) -> bool:
    return all(math.isfinite(v) for v in values)


class Controller:
    """One strategy driving the traversal mission. Not thread-safe except :meth:`go`."""

    def __init__(self, config: ControllerConfig, hallway: Hallway = PAPER_HALLWAY) -> None:
        self.config = config
        self.hallway = hallway
        self.strategy = make_strategy(config.strategy, config.mission.traversals, config.mppi.seed, config.legibility)
        self.published = PublishedObjective(config, hallway) if config.profile == "paper" else None
        self.functional: list[Critic] = []
        self.legible: Critic | None = None
        if self.published is None:
            unknown = sorted(set(config.critics) - set(CRITICS))
            if unknown:
                raise ValueError(f"unknown critic(s) {unknown} in critics; allowed: {sorted(CRITICS)}")
            self.functional = [build_critic(n, config.critics.get(n)) for n in FUNCTIONAL]
            if self.strategy.critic:
                self.legible = build_critic(self.strategy.critic, config.critics.get(self.strategy.critic))
        self.solver = MPPI(config.mppi, config.limits)
        self.mission = Mission(config.mission, hallway, config.limits)
        if self.published is not None:
            self.published.set_goal(self.mission.destination)
        self._weights = step_weights(config.mppi.horizon)
        # J = a_F * J_F + a_L * J_L as one product of coefficients and the stacked terms, with and without
        # the legibility term (it is off when no human is ahead).
        on = [c for c in self.functional if c.enabled]
        a_f, a_l = config.legibility.a_functional, config.legibility.a_legibility
        self._functional_terms = (on, tuple(c.name for c in on), torch.full((len(on),), a_f))
        self._legible_terms = None
        if self.legible is not None and self.legible.enabled:
            both = [*on, self.legible]
            self._legible_terms = (both, tuple(c.name for c in both), torch.tensor([a_f] * len(on) + [a_l]))
        self._step_times = [k * config.mppi.dt for k in range(1, config.mppi.horizon + 1)]
        self._last_solve_t: float | None = None
        self._last = Command.zero()
        self._human_starts: dict[str, tuple[float, float]] = {}

    # -- public API -----------------------------------------------------------------------------------
    @property
    def phase(self) -> Phase:
        return self.mission.phase

    @property
    def done(self) -> bool:
        return self.mission.phase is Phase.DONE

    @property
    def ready(self) -> bool:
        return self.mission.phase is Phase.READY

    @property
    def limits(self) -> tuple[float, float]:
        return (self.config.limits.v_max, self.config.limits.omega_max)

    def go(self) -> None:
        """The external go signal (gong). Kept until the robot is ready; ignored while driving."""
        self.mission.go()

    def config_dict(self) -> dict[str, Any]:
        """The full configuration: settings, hallway, and every cost term with the parameters it ran with."""
        data = self.config.to_dict()
        data["hallway"] = self.hallway.to_dict()
        if self.published is not None:
            data["terms"] = self.published.describe()
        else:
            critics = [*self.functional, *([self.legible] if self.legible else [])]
            data["terms"] = {c.name: {"critic": type(c).__name__, **asdict(c)} for c in critics}
        return data

    @torch.inference_mode()
    def step(self, obs: Observation) -> tuple[Command, Debug]:
        """Decide the command for this tick and explain it."""
        robot = obs.robot
        if not _finite(robot.x, robot.y, robot.yaw, robot.v, robot.omega, obs.t):
            self._last = Command.zero()
            return self._last, self._debug(["invalid_observation"])
        humans = tuple(h for h in obs.humans if _finite(h.x, h.y, h.vx, h.vy))
        events = self.mission.update(robot)
        if len(humans) != len(obs.humans):
            events.append("human_dropped")
        if "traversal_start" in events:
            self._begin_traversal(obs, humans)
        phase = self.mission.phase
        if phase is Phase.DRIVING:
            command, debug = self._drive(obs, humans, events)
        else:
            command = self.mission.turn_command(robot) if phase is Phase.TURNING else Command.zero()
            debug = self._debug(events)
        self._last = command
        return command, debug

    # -- internals ------------------------------------------------------------------------------------
    def _scene(self, obs: Observation, humans: tuple[HumanState, ...]) -> Scene:
        return Scene(
            robot=obs.robot,
            humans=humans,
            hallway=self.hallway,
            dest_end=self.mission.dest_end,
            traversal=self.mission.traversal,
            robot_start=self.mission.traversal_start or (obs.robot.x, obs.robot.y),
            human_starts=self._human_starts,
            prediction_time=self.config.mppi.horizon * self.config.mppi.dt,
            inattention=self.config.legibility.inattention,
        )

    def _begin_traversal(self, obs: Observation, humans: tuple[HumanState, ...]) -> None:
        self._human_starts = {h.id: (h.x, h.y) for h in humans}
        self._last_solve_t = None
        scene = self._scene(obs, humans)
        self.strategy.begin_traversal(scene)
        if self.published is None:
            self.solver.reset()
        else:  # the published controllers switch goals without touching the sampler or the history
            side = -1 if self.config.strategy == "PL" and self.strategy.current_lane(scene) == 0 else 1
            self.published.set_goal(self.mission.destination, side)

    def _drive(self, obs: Observation, humans: tuple[HumanState, ...], events: list[str]) -> tuple[Command, Debug]:
        started = time.perf_counter()
        cfg = self.config
        for h in humans:
            self._human_starts.setdefault(h.id, (h.x, h.y))
        scene = self._scene(obs, humans)
        if self.published is None:
            choice = self.strategy.choose(scene)
            cost = self._cost_function(humans, choice, scene)
        else:
            engaged = self.published.gate(obs.robot, humans)
            cost = self._published_cost(obs.robot, humans, engaged)
        if self._last_solve_t is not None and cfg.mppi.warm_start == "elapsed":
            self.solver.shift(obs.t - self._last_solve_t)
        self._last_solve_t = obs.t
        result = self.solver.solve(obs.robot.x, obs.robot.y, obs.robot.yaw, cost)
        if self.published is not None:
            choice = self._published_choice(obs.robot)
        command = Command(result.v, result.omega)  # the solver returns controls clamped to the limits
        plan = result.plan_states
        side = self._plan_side(plan, scene)
        lane = choice.lane or (lane_of_side(1 if side == "right" else -1, scene.dest_end) if side else None)
        debug = Debug(
            strategy=cfg.strategy,
            phase=Phase.DRIVING,
            traversal=self.mission.traversal,
            intent_names=choice.names,
            intents=choice.positions,
            g_star=choice.g_star,
            belief=choice.belief,
            passing_side=side,
            lane=lane,
            cost_breakdown=result.breakdown,
            plan=plan,
            rollouts=result.top_states,
            rollout_costs=result.top_costs,
            events=tuple(events),
            solve_ms=(time.perf_counter() - started) * 1e3,
        )
        return command, debug

    def _people(self, humans: tuple[HumanState, ...]) -> dict[str, torch.Tensor]:
        """The humans' predicted positions (H, T) and current velocities (H,), as the critics take them."""
        cfg = self.config
        predicted = predict_constant_velocity(humans, cfg.mppi.horizon, cfg.mppi.dt)
        velocities = np.array(([h.vx for h in humans], [h.vy for h in humans]), dtype=np.float32)
        return {
            "human_x": torch.from_numpy(predicted[0]),
            "human_y": torch.from_numpy(predicted[1]),
            "human_vx": torch.from_numpy(velocities[0]),
            "human_vy": torch.from_numpy(velocities[1]),
        }

    def _critic_data(self, controls: torch.Tensor, traj: Trajectories, goal, people: dict, **extra) -> CriticData:
        return CriticData(
            controls=controls,
            traj=traj,
            dt=self.config.mppi.dt,
            goal=goal,
            hallway=self.hallway,
            prev_v=self._last.v,
            prev_omega=self._last.omega,
            step_weights=self._weights,
            **people,
            **extra,
        )

    def _cost_function(self, humans: tuple[HumanState, ...], choice: IntentChoice, scene: Scene):
        people = self._people(humans)
        intents = _float_tensor(choice.positions) if len(choice.positions) else None
        side, side_weight = _float_tensor(choice.side), _float_tensor(choice.side_weight)
        # Legibility speaks to the person this traversal meets; once they are behind the robot it is off.
        addressed = scene.encounter is not None and self._legible_terms is not None
        critics, names, coefficients = self._legible_terms if addressed else self._functional_terms
        goal = self.mission.destination
        extra = {
            "inattention": self.config.legibility.inattention,
            "intents": intents,
            "g_star": choice.g_star,
            "intent_start": scene.robot_start,
            "side": side,
            "side_weight": side_weight,
        }

        def cost(controls: torch.Tensor, traj: Trajectories):
            if not critics:
                nothing = torch.zeros(controls.shape[0])
                return nothing, names, nothing.new_zeros(0, controls.shape[0])
            data = self._critic_data(controls, traj, goal, people, **extra)
            terms = torch.stack([c.score(data) for c in critics])
            return coefficients @ terms, names, terms

        return cost

    def _published_cost(self, robot, humans: tuple[HumanState, ...], engaged: list[bool]):
        people = self._people(humans)
        robot_velocity = (robot.v * math.cos(robot.yaw), robot.v * math.sin(robot.yaw))
        objective = self.published

        def cost(controls: torch.Tensor, traj: Trajectories):
            data = self._critic_data(controls, traj, objective.destination, people, robot_velocity=robot_velocity)
            return objective.cost(data, engaged)

        return cost

    def _published_choice(self, robot) -> IntentChoice:
        """What the paper profile steered for this tick, in the record's terms (after DPL's choice)."""
        objective = self.published
        strategy = self.config.strategy
        names = {"GL": ("-y end", "+y end"), "PL": (*LANES, "destination"), "DPL": (*LANES, "destination")}
        g_star = objective.g_star
        lane = LANES[g_star] if strategy in ("PL", "DPL") and g_star is not None and g_star < 2 else None
        return IntentChoice(
            names.get(strategy, ()),
            objective.intents.astype(np.float64),
            g_star,
            objective.belief(robot.x, robot.y),
            lane,
        )

    def _plan_side(self, plan: np.ndarray, scene: Scene) -> str | None:
        """Passing side (robot frame) of the chosen plan around the nearest human ahead: which side of the
        robot the person is on at the plan's predicted closest approach; None without a human ahead."""
        human = scene.encounter
        if human is None:
            return None
        # T points: plain floats cost less than array operations
        closest, lateral = math.inf, 0.0
        for t, (x, y, _) in zip(self._step_times, plan[1:].tolist(), strict=True):
            gap_x, gap_y = x - (human.x + human.vx * t), y - (human.y + human.vy * t)
            if gap_x * gap_x + gap_y * gap_y < closest:
                closest, lateral = gap_x * gap_x + gap_y * gap_y, gap_x * scene.dest_end
        if abs(lateral) < 1e-3:
            return None
        return "right" if lateral > 0 else "left"

    def _debug(self, events: list[str]) -> Debug:
        return Debug(
            strategy=self.config.strategy,
            phase=self.mission.phase,
            traversal=self.mission.traversal,
            events=tuple(events),
        )


def make_controller(
    strategy: str, hallway: Hallway | None = None, profile: str = "tuned", **overrides: Any
) -> Controller:
    """Build a controller for ``strategy`` ("GL", "PL", "DPL", "SM", "NL") under ``profile``.

    ``profile`` is "tuned" (this project's critics, the default) or "paper" (the published implementation,
    ``controller.profiles``).
    ``overrides`` are flat setting names (``samples=2000``, ``horizon=56``, ``dt=0.05``, ``traversals=6``,
    ``seed=1``, ``inattention=4.0``, ...) and ``critics={"humans": {"weight": 300}}`` for critic settings.
    Unknown names and out-of-range values raise ``ValueError`` naming the field and the allowed range.
    """
    check_choice("strategy", strategy, STRATEGIES)
    return Controller(profile_config(strategy, profile, **overrides), hallway or PAPER_HALLWAY)
