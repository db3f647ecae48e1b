"""The "paper-ordinal" response model against the paper's subjective results.

Panels of simulated participants answer RoSAS, L1/L2 and NASA-TLX after each strategy (Study 1: the five
strategies, not distracted; Study 2: DPL, SM, NL at the distraction level), each in a cyclic Latin-square
order and with no contact. Each panel's subscale scores are fitted with the report's model (``score ~
algorithm + order``, a random intercept per participant, Satterthwaite EMMs, BH-adjusted pairs): the
mean EMMs over panels against the paper's EMMs and CIs, and per paper contrast the share of panels in which
it is significant. ``--protocol`` also runs one virtual Study 1 through the real protocol (simulator,
recorder, tablet path, report) with the model and prints the report's EMMs.

Prints one JSON object as the last line:
{"study1": {"competence": {"SM": x, ...}, "discomfort": {...}, "l1": {...}, "tlx_mental": {...},
 "cells_in_paper_ci": k, "paper_pairs_significant": {"competence": {"SM-PL": share, ...}, ...},
 "other_pairs_significant": {...}}, "study2": {...}, "protocol": {...} | null, "panels": R, "participants": N}

``--quick``: 3 panels of 45 and no protocol run. Reported, never failed.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
os.environ.setdefault("MPLBACKEND", "Agg")

import pandas as pd  # noqa: E402

from analysis import emmeans, fit_mixed, pairwise  # noqa: E402
from server.study.instruments import get_instrument, score  # noqa: E402
from server.virtual.responses import PAPER, Experience, PaperOrdinal  # noqa: E402

STUDY1 = ("GL", "PL", "DPL", "SM", "NL")
STUDY2 = ("DPL", "SM", "NL")
#: The paper's significant pairs (Study 1 Table of RoSAS EMMs, letters; "Analysis" H1-H3 for L1 and Mental).
PAPER_PAIRS = {
    "competence": {"DPL-GL", "DPL-NL", "DPL-PL", "GL-SM", "NL-SM", "PL-SM"},
    "discomfort": {"DPL-GL", "DPL-PL"},
    "l1": {"GL-SM", "DPL-GL", "NL-SM", "PL-SM", "DPL-PL"},
    "tlx_mental": {"DPL-NL", "DPL-GL", "GL-SM"},
}
COLUMNS = ("competence", "discomfort", "l1", "tlx_mental")


def panel(participants: int, strategies, *, distracted: bool, seed: int) -> pd.DataFrame:
    rosas, legibility, tlx = (get_instrument(n, 1) for n in ("rosas", "legibility", "nasa_tlx"))
    model = PaperOrdinal(seed)
    rows = []
    for i in range(participants):
        person = model.respondent(i, distracted=distracted)
        for k in range(len(strategies)):
            strategy = strategies[(i + k) % len(strategies)]
            step, seen = f"post_trial_{k + 1}", Experience(strategy)
            scores = score(rosas, person.answers(rosas, step=step, experience=seen))
            rows.append(
                {
                    "participant": f"P{i:03d}",
                    "algorithm": strategy,
                    "order": str(k + 1),
                    "competence": scores["competence"],
                    "discomfort": scores["discomfort"],
                    "l1": person.answers(legibility, step=step, experience=seen)["L1"],
                    "tlx_mental": person.answers(tlx, step=step, experience=seen)["mental"],
                }
            )
    return pd.DataFrame(rows)


def _pair(a: str, b: str) -> str:
    return "-".join(sorted((a, b)))


def analyse(frame: pd.DataFrame, strategies) -> dict:
    """EMMs and significant (BH, p < .05) pairs per column, as the report's within model."""
    out = {}
    levels = {"algorithm": list(strategies), "order": sorted(frame["order"].unique())}
    for column in COLUMNS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_mixed(frame, f"{column} ~ algorithm + order", group="participant", levels=levels)
            emm = emmeans(fit, "algorithm")
            pairs = pairwise(fit, "algorithm", adjust="bh")
        out[column] = {
            "emm": {r.level: float(r.emmean) for r in emm.itertuples()},
            "significant": {_pair(r.level_a, r.level_b) for r in pairs.itertuples() if r.p_adj < 0.05},
        }
    return out


def summarise(fits: list[dict], strategies, paper_pairs: dict | None) -> dict:
    out: dict = {}
    for column in COLUMNS:
        out[column] = {s: round(sum(f[column]["emm"][s] for f in fits) / len(fits), 3) for s in strategies}
    if paper_pairs is not None:
        out["cells_in_paper_ci"] = sum(
            low <= out[scale][s] <= high
            for scale in ("competence", "discomfort")
            for s, (low, high) in PAPER[f"{scale}_ci"].items()
        )
    share = {}
    for column in COLUMNS:
        pairs = {_pair(a, b) for i, a in enumerate(strategies) for b in strategies[i + 1 :]}
        hits = {p: sum(p in f[column]["significant"] for f in fits) for p in sorted(pairs)}
        share[column] = {p: round(n / len(fits), 2) for p, n in hits.items()}
    if paper_pairs is None:
        out["pairs_significant"] = share
    else:
        for key, inside in (("paper_pairs_significant", True), ("other_pairs_significant", False)):
            out[key] = {c: {p: v for p, v in share[c].items() if (p in paper_pairs[c]) == inside} for c in COLUMNS}
    return out


def protocol_run(participants: int, traversals: int, seed: int, workers: int) -> dict:
    """One virtual Study 1 through the real protocol with the model; the report's EMMs."""
    import db
    from server.study.presets import STUDY_1
    from server.study.report_data import questionnaire_outcomes, study_report
    from server.study.studies import get_study
    from server.virtual.pool import TrialPool, progress_bar
    from server.virtual.study import run_virtual_study

    folder = tempfile.mkdtemp(prefix="virtual-responses-")
    engine = db.open_database(f"sqlite:///{folder}/virtual.sqlite3")
    started = time.perf_counter()
    with TrialPool(workers=workers) as pool:
        study = run_virtual_study(
            engine,
            STUDY_1,
            participants=participants,
            pool=pool,
            seed=seed,
            traversals=traversals,
            response_model="paper-ordinal",
            on_progress=progress_bar("virtual Study 1"),
        )
    with db.session_scope(engine) as session:
        outcomes = [o for o in questionnaire_outcomes(get_study(session, study.study_id))[0] if o.column in COLUMNS]
        report = study_report(session, study.study_id, figures=False, outcomes=outcomes)
    engine.dispose()
    block = report.data["within"][0]["outcomes"]
    contacts = sum(Experience.of_trial(r["strategy"], r).contact for r in study.results)
    return {
        "participants": participants,
        "traversals": traversals,
        "answers_stored": study.answers_stored,
        "contact_trials": contacts,
        "wall_s": round(time.perf_counter() - started, 1),
        **{
            c: {row["level"]: round(float(row["emmean"]), 3) for row in block[c].get("emmeans", [])}
            | {"letters": block[c].get("letters", {})}
            for c in COLUMNS
        },
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="3 panels, no protocol run")
    parser.add_argument("--panels", type=int, default=None, help="panels per study (default 20; quick 3)")
    parser.add_argument("--participants", type=int, default=PAPER["participants"])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--protocol", action="store_true", help="also run one virtual Study 1 (simulator, Ray)")
    parser.add_argument("--protocol-participants", type=int, default=10)
    parser.add_argument("--traversals", type=int, default=2)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args(argv)
    panels = args.panels or (3 if args.quick else 20)
    fits1 = [
        analyse(panel(args.participants, STUDY1, distracted=False, seed=args.seed + r), STUDY1) for r in range(panels)
    ]
    fits2 = [
        analyse(panel(args.participants, STUDY2, distracted=True, seed=args.seed + 1000 + r), STUDY2)
        for r in range(panels)
    ]
    result = {
        "study1": summarise(fits1, STUDY1, PAPER_PAIRS),
        "study2": summarise(fits2, STUDY2, None),
        "protocol": None,
        "panels": panels,
        "participants": args.participants,
    }
    for scale in ("competence", "discomfort"):
        for s in STUDY1:
            low, high = PAPER[f"{scale}_ci"][s]
            print(
                f"study1 {scale} {s}: sim {result['study1'][scale][s]} paper {PAPER[scale][s]} [{low}, {high}]",
                file=sys.stderr,
            )
    if args.protocol and not args.quick:
        result["protocol"] = protocol_run(args.protocol_participants, args.traversals, args.seed, args.workers)
    print(json.dumps(result))


if __name__ == "__main__":
    main()
