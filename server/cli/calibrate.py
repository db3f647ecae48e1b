"""`hallway calibrate`: fit the simulated population to the paper's Study 1 results and store it as a preset."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from controller import PRESET_DIR, save_population
from server.virtual.pool import add_ray_arguments


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "calibrate",
        help="fit the simulated participants to the paper's Study 1 (Optuna, trials on Ray)",
        description="Fit the population of simulated participants to the paper's Study 1 CRT, R_robot and "
        "walking speed; store the result as the next population preset with its fit report and history plot.",
    )
    p.add_argument("--budget", type=int, default=40, help="Optuna trials (default 40)")
    p.add_argument("--participants", type=int, default=6, help="simulated participants per proposal (default 6)")
    p.add_argument(
        "--traversals",
        type=int,
        default=6,
        help="traversals per simulated trial (default 6, the paper's)",
    )
    p.add_argument("--strategies", default="SM,DPL,PL,NL,GL", help="comma-separated (default all five)")
    add_ray_arguments(p)
    p.add_argument("--seed", type=int, default=0, help="seeds the participant panel and the sampler")
    p.add_argument(
        "--confirm",
        type=int,
        default=0,
        help="re-run the K best proposals on a held-out panel and store the best there (default 0: off)",
    )
    p.add_argument(
        "--confirm-participants", type=int, default=None, help="held-out panel size (default twice --participants)"
    )
    p.add_argument("--confirm-seed", type=int, default=None, help="held-out panel seed (default --seed + 1)")
    p.add_argument("--preset-dir", type=Path, default=PRESET_DIR, help="where population presets live")
    p.add_argument(
        "--base",
        default=None,
        help="where the search starts and what it leaves alone: a preset version (v3) or a population JSON file "
        "(default: the newest preset)",
    )
    p.set_defaults(handler=run)


def base_population(base: str | None, preset_dir: Path):
    """The population a search starts from: a stored version, a population JSON file, or the newest preset."""
    from controller import Population, load_population

    if base is None or not base.endswith(".json"):
        return load_population(base, preset_dir)
    path = Path(base)
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise ValueError(f"base must be a preset version or a population JSON file, got {base!r}: {exc}") from exc
    return Population.from_dict(data.get("population", data))


def run(args: argparse.Namespace) -> int:
    from controller import STRATEGIES
    from server.virtual.calibration import calibrate, check_settings, confirm, history_plot
    from server.virtual.pool import TrialPool

    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    bad = [s for s in strategies if s not in STRATEGIES]
    if bad or not strategies:
        print(
            f"hallway calibrate: error: strategies must be among {list(STRATEGIES)}, got {bad or '[]'}", file=sys.stderr
        )
        return 2

    def show(done: int, total: int, best: float) -> None:
        print(
            f"\rcalibrate: {done}/{total} trials, best loss {best:.2f}",
            end="" if done < total else "\n",
            file=sys.stderr,
            flush=True,
        )

    confirm_participants = 2 * args.participants if args.confirm_participants is None else args.confirm_participants
    confirm_seed = args.seed + 1 if args.confirm_seed is None else args.confirm_seed
    try:
        check_settings(budget=args.budget, participants=args.participants, traversals=args.traversals)
        if args.confirm < 0 or args.confirm > args.budget:
            raise ValueError(f"confirm must be an integer in [0, budget={args.budget}], got {args.confirm}")
        if args.confirm:
            if not 1 <= confirm_participants <= 1000:
                raise ValueError(f"confirm-participants must be an integer in [1, 1000], got {confirm_participants}")
            if confirm_seed == args.seed:
                raise ValueError(f"confirm-seed must differ from seed ({args.seed}): the held-out panel is another one")
        base = base_population(args.base, args.preset_dir)
        with TrialPool(workers=args.workers, address=args.ray_address) as pool:
            result = calibrate(
                pool,
                budget=args.budget,
                participants=args.participants,
                traversals=args.traversals,
                strategies=strategies,
                seed=args.seed,
                base=base,
                on_batch=show,
            )
            if args.confirm:
                result = confirm(
                    pool,
                    result,
                    base=base,
                    keep=args.confirm,
                    participants=confirm_participants,
                    traversals=args.traversals,
                    seed=confirm_seed,
                    strategies=strategies,
                )
    except ValueError as exc:
        print(f"hallway calibrate: error: {exc}", file=sys.stderr)
        return 2
    settings = {k: getattr(args, k) for k in ("budget", "participants", "traversals", "seed", "workers", "confirm")}
    settings["strategies"] = strategies
    settings["base"] = args.base or base.version
    report = result.report(settings)
    path = save_population(result.population, report, args.preset_dir)
    plot = history_plot(result.history, path.with_suffix(".history.png"), result.confirmation)
    print(
        json.dumps(
            {
                "preset": str(path),
                "plot": str(plot),
                "best_loss": report["best_loss"],
                "cells_in_ci": report["cells_in_ci"],
                "cells": report["cells"],
            }
        )
    )
    return 0
