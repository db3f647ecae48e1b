"""Virtual studies against the paper: simulated Study 1 (letters, cells inside the paper's CIs), held-out
Study 2 under distraction (orderings), wall time, and trials per second at 1 and 2 Ray workers.

Prints one JSON object as the last line:
{"study1": {"crt": {...}, "r_robot": {...}, "letters_crt": {...}, "letters_r_robot": {...}, "cells_in_paper_ci": k,
            "encounters_in_conflict": {...}, "trials_with_contact": {...},
            "ci_half_width": {"crt": {"sim": {...}, "paper": {...}}, "r_robot": {...}}},
 "study2": {"crt": {...}, "r_robot": {...}, "trials_with_contact": {...}},
 "study1_wall_s": x, "trials_per_s": {"1": x, "2": x}}

Both studies run through ``server.virtual.study.run_virtual_study`` (the real protocol, the recorder, the
report's mixed models, EMMs and BH letters) with the newest population preset and the paper profile, in a
throw-away SQLite database. ``encounters_in_conflict`` is, per strategy, the share of encounters with any
conflict (MPD under d0): R_robot is computed on those alone. ``ci_half_width`` sets the half-widths of the
simulated EMMs' 95 % CIs beside the paper's: the letters and any power estimate rest on that spread.
``trials_with_contact`` is, per strategy, the share of trials in which the person touched the robot. The
full run uses 45 participants per study (Study 2: all 45 at the "distraction" level, as the paper's new
cohort); ``--quick`` uses 6 and 3 traversals per trial.
Targets (issue): the paper's letter groups, >= 8 of 10 Study 1 cells inside the paper's CIs, Study 2's
orderings, Study 1 within 5 minutes, near-linear trials/s. They are reported, never failed.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("MPLBACKEND", "Agg")

import db  # noqa: E402
from controller import load_population  # noqa: E402
from server.study.presets import STUDY_1, STUDY_2  # noqa: E402
from server.study.report_data import study_report  # noqa: E402
from server.virtual.calibration import cell_means, panel_specs  # noqa: E402
from server.virtual.evaluate import CONFLICT_SHARE  # noqa: E402
from server.virtual.pool import TrialPool, progress_bar  # noqa: E402
from server.virtual.study import run_virtual_study  # noqa: E402
from server.virtual.targets import STUDY1, STUDY1_LETTERS, STUDY2, STUDY2_ORDER  # noqa: E402

CRT, RR = "conflict_resolution_time_s", "robot_responsibility"


def _emms(report, measure: str) -> tuple[dict[str, float], dict[str, str], dict[str, float]]:
    """EMMs, BH letters and the half-widths of the EMMs' 95 % CIs of one measure."""
    within = max(report.data["within"], key=lambda b: b["n_participants"])  # Study 2: the distraction cohort
    block = within["outcomes"].get(measure, {})
    if "error" in block or not block:
        print(f"{measure}: no model ({block.get('error', 'no data')})", file=sys.stderr)
        return {}, {}, {}
    means = {row["level"]: round(float(row["emmean"]), 3) for row in block["emmeans"]}
    halves = {row["level"]: round((float(row["ci_high"]) - float(row["ci_low"])) / 2.0, 3) for row in block["emmeans"]}
    return means, dict(block.get("letters", {})), halves


def paper_half_widths(measure: str) -> dict[str, float]:
    return {s: round((high - low) / 2.0, 3) for s, (_, low, high) in STUDY1[measure].items()}


def run_study(definition, *, participants: int, traversals: int | None, level: str | None, seed: int, workers: int):
    folder = tempfile.mkdtemp(prefix="virtual-bench-")
    engine = db.open_database(f"sqlite:///{folder}/virtual.sqlite3")
    started = time.perf_counter()
    with TrialPool(workers=workers) as pool:
        study = run_virtual_study(
            engine,
            definition,
            participants=participants,
            pool=pool,
            seed=seed,
            traversals=traversals,
            level=level,
            on_progress=progress_bar(definition.name[:20]),
        )
    with db.session_scope(engine) as session:
        report = study_report(session, study.study_id, figures=False)
    wall = time.perf_counter() - started
    engine.dispose()
    return report, wall, study.results


def shares(results) -> tuple[dict[str, float | None], dict[str, float]]:
    """Per strategy, the mean share of a trial's encounters in conflict (what R_robot is computed on), and the
    share of trials in which the person touched the robot (the paper's people did not walk into it)."""
    means = cell_means(results)
    conflict = {s: (round(v, 3) if math.isfinite(v) else None) for s, v in means[CONFLICT_SHARE].items()}
    return conflict, {s: round(v, 3) for s, v in means["contact"]["by_strategy"].items()}


def same_order(means: dict[str, float], groups: list[list[str]]) -> bool:
    """Every strategy of a higher paper group has a higher simulated mean than every one of a lower group."""
    for i, high in enumerate(groups):
        for low in groups[i + 1 :]:
            if any(s not in means for s in high + low):
                return False
            if min(means[s] for s in high) <= max(means[s] for s in low):
                return False
    return True


def same_letter_groups(sim: dict[str, str], paper: dict[str, str]) -> bool:
    """Two strategies share a letter in the simulation exactly when they share one in the paper."""
    names = sorted(paper)
    for i, a in enumerate(names):
        for b in names[i + 1 :]:
            if (bool(set(sim.get(a, "")) & set(sim.get(b, "")))) != (paper[a] == paper[b]):
                return False
    return True


def throughput(workers: int, specs) -> float:
    with TrialPool(workers=workers) as pool:
        pool.map(specs[:workers])  # warm the workers (imports, torch) before timing
        started = time.perf_counter()
        pool.map(specs)
        return round(len(specs) / (time.perf_counter() - started), 3)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="6 participants, 3 traversals per trial")
    parser.add_argument("--participants", type=int, default=None)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    n = args.participants or (6 if args.quick else 45)
    traversals = 3 if args.quick else None
    population = load_population()
    print(f"population preset {population.version}", file=sys.stderr)

    report1, wall1, results1 = run_study(
        STUDY_1, participants=n, traversals=traversals, level=None, seed=args.seed, workers=args.workers
    )
    crt, letters_crt, halves_crt = _emms(report1, CRT)
    rr, letters_rr, halves_rr = _emms(report1, RR)
    inside = 0
    for measure, sim in ((CRT, crt), (RR, rr)):
        for s, (mean, low, high) in STUDY1[measure].items():
            ok = s in sim and low <= sim[s] <= high
            inside += ok
            print(
                f"study1 {measure} {s}: sim {sim.get(s)} paper {mean} [{low}, {high}] {'inside' if ok else 'outside'}",
                file=sys.stderr,
            )
    print(
        f"study1 letters CRT {letters_crt} (paper {STUDY1_LETTERS[CRT]}, same groups: "
        f"{same_letter_groups(letters_crt, STUDY1_LETTERS[CRT])}); R_robot {letters_rr} (paper "
        f"{STUDY1_LETTERS[RR]}, same groups: {same_letter_groups(letters_rr, STUDY1_LETTERS[RR])})",
        file=sys.stderr,
    )
    conflict1, contact1 = shares(results1)
    print(f"study1 encounters in conflict (R_robot's base) {conflict1}", file=sys.stderr)
    print(f"study1 trials with a contact {contact1}", file=sys.stderr)
    print(f"study1: {len(results1)} trials in {wall1:.1f} s", file=sys.stderr)

    report2, wall2, results2 = run_study(
        STUDY_2, participants=n, traversals=traversals, level="distraction", seed=args.seed + 1, workers=args.workers
    )
    crt2, _, _ = _emms(report2, CRT)
    rr2, _, _ = _emms(report2, RR)
    for measure, sim in ((CRT, crt2), (RR, rr2)):
        for s, mean in STUDY2[measure].items():
            print(f"study2 {measure} {s}: sim {sim.get(s)} paper {mean}", file=sys.stderr)
        print(
            f"study2 {measure} paper ordering {STUDY2_ORDER[measure]} reproduced: "
            f"{same_order(sim, STUDY2_ORDER[measure])}",
            file=sys.stderr,
        )
    conflict2, contact2 = shares(results2)
    print(f"study2 encounters in conflict {conflict2}", file=sys.stderr)
    print(f"study2 trials with a contact {contact2}", file=sys.stderr)
    print(f"study2: {len(results2)} trials in {wall2:.1f} s", file=sys.stderr)

    specs = panel_specs(
        population, participants=4 if args.quick else 8, strategies=("SM", "NL"), traversals=2, seed=args.seed
    )
    rates = {str(w): throughput(w, specs) for w in (1, 2)}
    print(f"trials per second: {rates}", file=sys.stderr)
    print(
        json.dumps(
            {
                "study1": {
                    "crt": crt,
                    "r_robot": rr,
                    "letters_crt": letters_crt,
                    "letters_r_robot": letters_rr,
                    "cells_in_paper_ci": inside,
                    "encounters_in_conflict": conflict1,
                    "trials_with_contact": contact1,
                    "ci_half_width": {
                        "crt": {"sim": halves_crt, "paper": paper_half_widths(CRT)},
                        "r_robot": {"sim": halves_rr, "paper": paper_half_widths(RR)},
                    },
                },
                "study2": {"crt": crt2, "r_robot": rr2, "trials_with_contact": contact2},
                "study1_wall_s": round(wall1, 1),
                "trials_per_s": rates,
            }
        )
    )


if __name__ == "__main__":
    main()
