"""`hallway virtual-study STUDY`: the study's protocol with simulated participants, trials on Ray, then the report.

The study is stored as virtual (its own database under ``<data dir>/virtual/`` by default, the name marked
``[virtual]``) and no real-data export takes it. ``--replicates R`` adds simulation-based power.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from server.virtual.pool import add_ray_arguments
from server.virtual.response_models import DESCRIPTIONS, RESPONSE_MODELS

STUDIES = {"study1": "STUDY_1", "study2": "STUDY_2"}


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "virtual-study",
        help="run a study's protocol with simulated participants (stored as virtual), then its report",
        description="Enrol simulated participants, run every counterbalanced trial in the simulator as Ray tasks, "
        "store them through the recorder as a virtual study, and write the analysis report.",
    )
    p.add_argument("study", choices=sorted(STUDIES), help="the paper's study to run")
    p.add_argument("--participants", type=int, required=True, help="simulated participants")
    p.add_argument("--replicates", type=int, default=1, help="replicate panels for simulation-based power (default 1)")
    p.add_argument("--power-sweep", default="6,12,24,45,90", help="sample sizes of the power sweep")
    add_ray_arguments(p)
    p.add_argument("--traversals", type=int, default=None, help="override the study's traversals per trial")
    p.add_argument("--population", default=None, help="population preset (default: the newest)")
    p.add_argument(
        "--response-model",
        default="skip",
        choices=RESPONSE_MODELS,
        help="questionnaire response model, one of the declared (docs/virtual.md): "
        + "; ".join(f"{name}: {DESCRIPTIONS[name]}" for name in RESPONSE_MODELS)
        + " (default: skip)",
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--database-url", default=None, help="default: sqlite under <data dir>/virtual/")
    p.add_argument("--out", type=Path, default=None, help="report folder (default <data dir>/virtual/reports/...)")
    p.add_argument("--no-figures", action="store_true", help="numbers only (faster)")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("MPLBACKEND", "Agg")
    import db
    from server.settings import get_settings
    from server.study import presets
    from server.virtual import store
    from server.virtual.pool import TrialPool, progress_bar
    from server.virtual.power import power
    from server.virtual.study import plan_specs, run_virtual_study

    if not 1 <= args.replicates <= 1000:
        print(f"hallway virtual-study: error: replicates must be in [1, 1000], got {args.replicates}", file=sys.stderr)
        return 2
    if args.response_model not in RESPONSE_MODELS:
        print(f"hallway virtual-study: error: response-model must be one of {list(RESPONSE_MODELS)}", file=sys.stderr)
        return 2
    definition = getattr(presets, STUDIES[args.study])
    data_dir = get_settings().data_dir
    url = args.database_url or store.database_url(data_dir)
    label = store.run_label(args.participants, args.seed)
    engine = db.open_database(url)
    try:
        with TrialPool(workers=args.workers, address=args.ray_address) as pool:
            study = run_virtual_study(
                engine,
                definition,
                participants=args.participants,
                pool=pool,
                seed=args.seed,
                label=label,
                population=args.population,
                response_model=args.response_model,
                traversals=args.traversals,
                on_progress=progress_bar("virtual study"),
            )
            replicates = [study.results]
            for r in range(1, args.replicates):
                protocol: dict[str, tuple] = {}
                for row in study.results:  # each participant keeps its level and counterbalanced order
                    protocol.setdefault(row["participant"], (row["level"], []))[1].append(row["condition"])
                plan = [(code, level, order) for code, (level, order) in protocol.items()]
                defn = (
                    definition
                    if args.traversals is None
                    else definition.model_copy(update={"traversals_per_trial": args.traversals})
                )
                specs = plan_specs(defn, plan, seed=args.seed + 7919 * r, population=args.population)
                rows = pool.map(specs, progress_bar(f"replicate {r + 1}/{args.replicates}"))
                replicates.append(
                    [
                        row | {"participant": s.participant_code, "condition": s.condition, "level": s.level}
                        for s, row in zip(specs, rows, strict=True)
                    ]
                )
        run = {
            "source_study_id": None,
            "source_study": args.study,
            "database": url,
            "seed": args.seed,
            "traversals": args.traversals or definition.traversals_per_trial,
            "response_model": args.response_model,
            "population": args.population,
        }
        out = args.out or store.report_folder(data_dir, study.study_id, study.name)
        summary = store.write_virtual_report(engine, study, out, figures=not args.no_figures, run=run)
    except ValueError as exc:
        print(f"hallway virtual-study: error: {exc}", file=sys.stderr)
        return 2
    finally:
        engine.dispose()
    if args.replicates > 1:
        sweep = [int(n) for n in args.power_sweep.split(",") if n.strip()]
        summary["power"] = power(replicates, sweep=sweep, seed=args.seed)
    print(json.dumps(summary))
    return 0
