"""Fit the simulated population to the paper's Study 1 objective results with Optuna, trials on Ray.

Each Optuna trial proposes population medians; a fixed panel of simulated participants (the same random
draws for every proposal) walks every strategy of Study 1 with the paper profile, and the loss is the sum
over cells of ((simulated mean - paper mean) / CI half-width)^2 for conflict-resolution time and R_robot,
each capped at ``CELL_CAP``, plus the walking speed against the paper's 1.11 m/s (sd 0.02). The cap is there
because the target is the number of cells inside the paper's CIs: uncapped, one cell the model cannot reach
(20 half-widths off counts 400) outweighs every other cell, and the search gives them all up chasing it.
Proposals are evaluated ``batch`` at a time so all their simulated trials run in parallel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from controller import PAPER_HALLWAY, Population, load_population
from server.virtual.evaluate import CONFLICT_SHARE, CRT, R_ROBOT, TrialSpec
from server.virtual.pool import TrialPool
from server.virtual.targets import STUDY1, WALKING_SPEED

SPACE: dict[str, tuple[float, float, bool]] = {
    "attention": (0.2, 5.0, True),
    "evidence_scale": (0.1, 0.6, False),
    "commit_confidence": (0.6, 0.97, False),
    "comfort_mpd": (0.5, 1.2, False),
    "urgency_time": (0.4, 2.5, False),
    "adapt_time": (0.3, 1.5, False),
    "slow_down": (0.0, 0.4, False),
    "keep_right": (0.55, 0.9, False),
    "speed": (0.9, 1.5, False),
    "max_accel": (0.6, 2.5, False),
    "reaction_delay": (0.1, 1.2, False),
    "max_lateral_speed": (0.2, 1.0, False),
    "max_lateral_accel": (0.5, 3.0, False),
    "sway": (0.0, 0.06, False),
    "robot_lag": (0.0, 0.5, False),
}
"""Searched: name -> (low, high, log scale), inside each documented range. All are population medians except
``robot_lag``, the simulated base's velocity-response lag (``Population.robot_lag``)."""

CELL_CAP = 16.0
"""Most a cell adds to the loss (4 CI half-widths off); a cell without a finite simulated mean adds this too."""
SPEED_SD = 0.02
CONTACT_PENALTY = 400.0
"""Loss per unit share of simulated trials in which the person touched the robot (separation at or under the
combined radius), in the strategy where that share is largest: people who walk into the robot are not the
paper's people, however well the means fit, and a failure under one strategy is not diluted by the others."""


def candidate(base: Population, values: Mapping[str, float]) -> Population:
    """``base`` with the searched values: the medians, and the base's lag."""
    medians = {k: v for k, v in values.items() if k != "robot_lag"}
    return replace(base.with_median(**medians), robot_lag=values.get("robot_lag", base.robot_lag))


def panel_specs(
    population: Population,
    *,
    participants: int,
    strategies: Sequence[str],
    traversals: int,
    seed: int,
    distracted: bool = False,
) -> list[TrialSpec]:
    """Every participant of a seeded panel walking every strategy (participant i keeps its draw and seed)."""
    rng = np.random.default_rng(seed)
    people = [population.sample(rng, distracted=distracted).to_dict() for _ in range(participants)]
    return [
        TrialSpec(strategy, person, seed=seed * 1000 + i + 1, traversals=traversals, actuation_lag=population.robot_lag)
        for i, person in enumerate(people)
        for strategy in strategies
    ]


def panel_means(
    pool: TrialPool,
    populations: Sequence[Population],
    *,
    participants: int,
    strategies: Sequence[str],
    traversals: int,
    seed: int,
) -> list[dict[str, dict[str, float]]]:
    """The cell means of each population on the same seeded panel, all their trials run in parallel at once."""
    specs_per = [
        panel_specs(pop, participants=participants, strategies=strategies, traversals=traversals, seed=seed)
        for pop in populations
    ]
    results = pool.map([spec for specs in specs_per for spec in specs])
    out, offset = [], 0
    for specs in specs_per:
        out.append(cell_means(results[offset : offset + len(specs)]))
        offset += len(specs)
    return out


def cell_means(results: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """measure -> strategy -> mean over participants (NaN trials left out), plus the walking speed and, per
    strategy, the share of encounters in conflict."""
    out: dict[str, dict[str, float]] = {CRT: {}, R_ROBOT: {}, CONFLICT_SHARE: {}}
    strategies = sorted({r["strategy"] for r in results})
    for measure in (CRT, R_ROBOT, CONFLICT_SHARE):
        for s in strategies:
            values = [r[measure] for r in results if r["strategy"] == s and math.isfinite(r.get(measure, math.nan))]
            out[measure][s] = float(np.mean(values)) if values else math.nan
    speeds = [r["walking_speed"] for r in results if math.isfinite(r["walking_speed"])]
    out["walking_speed"] = {"all": float(np.mean(speeds)) if speeds else math.nan}
    touched = {
        s: [
            r["min_separation"] <= PAPER_HALLWAY.combined_radius
            for r in results
            if r["strategy"] == s and "min_separation" in r
        ]
        for s in strategies
    }
    every = [t for shares in touched.values() for t in shares]
    by_strategy = {s: float(np.mean(v)) for s, v in touched.items() if v}
    worst = max(by_strategy.values(), default=0.0)
    share = float(np.mean(every)) if every else 0.0
    out["contact"] = {"share": share, "worst_strategy": worst, "by_strategy": by_strategy}
    return out


def loss(means: Mapping[str, Mapping[str, float]]) -> float:
    total = 0.0
    for measure, cells in STUDY1.items():
        for strategy, (mean, low, high) in cells.items():
            if strategy not in means[measure]:
                continue
            sim = means[measure][strategy]
            half = (high - low) / 2.0
            total += CELL_CAP if not math.isfinite(sim) else min(CELL_CAP, ((sim - mean) / half) ** 2)
    speed = means["walking_speed"]["all"]
    total += CELL_CAP if not math.isfinite(speed) else ((speed - WALKING_SPEED["attentive"]) / SPEED_SD) ** 2
    total += CONTACT_PENALTY * means.get("contact", {}).get("worst_strategy", 0.0)
    return float(total)


def fit_table(means: Mapping[str, Mapping[str, float]]) -> list[dict[str, Any]]:
    """One row per cell: target, CI, simulated mean, inside the CI; R_robot rows also give the share of the
    strategy's encounters in conflict, the ones R_robot rests on."""
    rows = []
    for measure, cells in STUDY1.items():
        for strategy, (mean, low, high) in cells.items():
            sim = means[measure].get(strategy, math.nan)
            row = {
                "measure": measure,
                "strategy": strategy,
                "target": mean,
                "ci": [low, high],
                "simulated": None if not math.isfinite(sim) else round(sim, 4),
                "inside_ci": bool(math.isfinite(sim) and low <= sim <= high),
            }
            if measure == R_ROBOT:
                share = means.get(CONFLICT_SHARE, {}).get(strategy, math.nan)
                row["encounters_in_conflict"] = None if not math.isfinite(share) else round(share, 3)
            rows.append(row)
    return rows


def check_settings(*, budget: int, participants: int, traversals: int) -> None:
    """Refuse a calibration budget, panel size or trial length outside its range, by name."""
    if not isinstance(budget, int) or not 1 <= budget <= 10_000:
        raise ValueError(f"budget must be an integer in [1, 10000], got {budget!r}")
    if not isinstance(participants, int) or not 1 <= participants <= 1000:
        raise ValueError(f"participants must be an integer in [1, 1000], got {participants!r}")
    if not isinstance(traversals, int) or not 1 <= traversals <= 12:
        raise ValueError(f"traversals must be an integer in [1, 12], got {traversals!r}")


@dataclass
class Calibration:
    population: Population
    best_loss: float
    best_means: dict[str, dict[str, float]]
    history: list[dict[str, Any]]
    confirmation: dict[str, Any] | None = None
    """Set by :func:`confirm`: the held-out panel, each re-run proposal's losses, the one kept."""

    def report(self, settings: Mapping[str, Any]) -> dict[str, Any]:
        return {
            "objective": (
                "sum of squared CI-scaled errors (each capped at CELL_CAP), paper Study 1 CRT and R_robot per strategy"
                " + walking speed"
            ),
            "settings": dict(settings),
            "best_loss": round(self.best_loss, 4),
            "cells": fit_table(self.best_means),
            "walking_speed": {
                "target": WALKING_SPEED["attentive"],
                "simulated": self.best_means["walking_speed"]["all"],
            },
            "cells_in_ci": sum(row["inside_ci"] for row in fit_table(self.best_means)),
            "contact_share": self.best_means.get("contact", {}).get("share"),
            "history": [
                {"trial": h["trial"], "loss": round(h["loss"], 4), "params": h["params"]} for h in self.history
            ],
            **({"confirmation": self.confirmation} if self.confirmation is not None else {}),
        }


def calibrate(
    pool: TrialPool,
    *,
    budget: int,
    participants: int,
    traversals: int,
    strategies: Sequence[str] = ("SM", "DPL", "PL", "NL", "GL"),
    seed: int = 0,
    base: Population | None = None,
    batch: int | None = None,
    on_batch: Callable[[int, int, float], None] | None = None,
) -> Calibration:
    """Search the population medians in :data:`SPACE` for ``budget`` Optuna trials."""
    import optuna

    check_settings(budget=budget, participants=participants, traversals=traversals)
    base = base or load_population()
    batch = batch or pool.workers
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(direction="minimize", sampler=optuna.samplers.TPESampler(seed=seed))
    # The first proposal is the base population itself (clipped into the space), so a fit never ends worse.
    start = {**base.median, "robot_lag": base.robot_lag}
    study.enqueue_trial({name: min(hi, max(lo, start[name])) for name, (lo, hi, _) in SPACE.items()})
    history: list[dict[str, Any]] = []
    best: tuple[float, Population, dict] | None = None
    done = 0
    while done < budget:
        trials = [study.ask() for _ in range(min(batch, budget - done))]
        candidates = []
        for trial in trials:
            values = {name: trial.suggest_float(name, lo, hi, log=log) for name, (lo, hi, log) in SPACE.items()}
            candidates.append((trial, values, candidate(base, values)))
        panel = panel_means(
            pool,
            [pop for _, _, pop in candidates],
            participants=participants,
            strategies=strategies,
            traversals=traversals,
            seed=seed,
        )
        for (trial, values, pop), means in zip(candidates, panel, strict=True):
            value = loss(means)
            study.tell(trial, value)
            history.append({"trial": trial.number, "loss": value, "params": values, "means": means})
            if best is None or value < best[0]:
                best = (value, pop, means)
        done += len(trials)
        if on_batch is not None:
            on_batch(done, budget, best[0])
    assert best is not None
    return Calibration(best[1], best[0], best[2], history)


def confirm(
    pool: TrialPool,
    search: Calibration,
    *,
    base: Population,
    keep: int,
    participants: int,
    traversals: int,
    seed: int,
    strategies: Sequence[str] = ("SM", "DPL", "PL", "NL", "GL"),
) -> Calibration:
    """Re-run the ``keep`` best proposals of ``search`` on a held-out panel and keep the best there.

    A search's best loss is partly its panel's luck: R_robot rests on the few encounters in conflict, so
    one seeded panel of a dozen participants can put a proposal inside CIs that a larger panel does not.
    The held-out panel (its own ``seed``, typically more participants) decides; the result's loss, means
    and cells are that panel's, and ``confirmation`` records every re-run proposal's two losses.
    """
    if not isinstance(keep, int) or not 1 <= keep <= len(search.history):
        raise ValueError(f"keep must be an integer in [1, {len(search.history)}] (the proposals), got {keep!r}")
    check_settings(budget=1, participants=participants, traversals=traversals)
    ranked = sorted(search.history, key=lambda h: h["loss"])[:keep]
    pops = [candidate(base, h["params"]) for h in ranked]
    panel = panel_means(pool, pops, participants=participants, strategies=strategies, traversals=traversals, seed=seed)
    rows, best = [], None
    for h, pop, means in zip(ranked, pops, panel, strict=True):
        value = loss(means)
        rows.append(
            {
                "trial": h["trial"],
                "search_loss": round(h["loss"], 4),
                "held_out_loss": round(value, 4),
                "held_out_cells_in_ci": sum(row["inside_ci"] for row in fit_table(means)),
            }
        )
        if best is None or value < best[0]:
            best = (value, pop, means, h["trial"])
    assert best is not None
    record = {
        "participants": participants,
        "traversals": traversals,
        "seed": seed,
        "kept_trial": best[3],
        "proposals": rows,
    }
    return Calibration(best[1], best[0], best[2], search.history, record)


def history_plot(
    history: Sequence[Mapping[str, Any]], path: Path, confirmation: Mapping[str, Any] | None = None
) -> Path:
    """The search history: each trial's loss and the best so far; with a confirmation, the re-run proposals'
    held-out losses and the one kept."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    losses = [h["loss"] for h in history]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.plot(range(len(losses)), losses, "o", ms=3, label="trial")
    ax.plot(range(len(losses)), np.minimum.accumulate(losses), "-", label="best so far")
    if confirmation is not None:
        rows = confirmation["proposals"]
        ax.plot([r["trial"] for r in rows], [r["held_out_loss"] for r in rows], "s", mfc="none", label="held out")
        kept = next(r for r in rows if r["trial"] == confirmation["kept_trial"])
        ax.plot([kept["trial"]], [kept["held_out_loss"]], "*", ms=12, label="kept")
    ax.set_yscale("log")
    ax.set_xlabel("Optuna trial")
    ax.set_ylabel("loss (CI-scaled squared error)")
    ax.set_title("Population calibration to the paper's Study 1")
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
