"""Where virtual studies and their reports go: the one road ``hallway virtual-study`` and the console share.

A virtual study lives in its own database, ``<data dir>/virtual/virtual.sqlite3`` by default. Its report
folder ``<data dir>/virtual/reports/<id>-<slug>/`` holds the analysis report (``report.html``, ``.json``,
``.csv``, figures) and :data:`MANIFEST`: what was run (the source study, participants, seed, response
model) and the summary. The manifest is what makes a folder a virtual run that the console lists and serves.
"""

from __future__ import annotations

import json
import math
import re
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

MANIFEST = "virtual-run.json"
DATABASE = "virtual.sqlite3"
_RUN_NAME = re.compile(r"^[0-9]+-[a-z0-9-]{1,60}$")


def virtual_dir(data_dir: Path | str) -> Path:
    path = Path(data_dir) / "virtual"
    path.mkdir(parents=True, exist_ok=True)
    return path


def database_url(data_dir: Path | str) -> str:
    """The virtual studies' own database (never the real study database)."""
    return f"sqlite:///{virtual_dir(data_dir) / DATABASE}"


def reports_dir(data_dir: Path | str) -> Path:
    return virtual_dir(data_dir) / "reports"


def run_label(participants: int, seed: int, now: datetime | None = None) -> str:
    """What tells runs of one study apart in the virtual study's name."""
    now = now or datetime.now(timezone.utc)
    return f"{participants} simulated, seed {seed}, {now:%Y-%m-%d %H:%M:%S} UTC"


def report_folder(data_dir: Path | str, study_id: int, name: str) -> Path:
    from server.exports.naming import slug

    return reports_dir(data_dir) / f"{study_id}-{slug(name)}"


def cell_summary(results: list[dict]) -> dict:
    """measure -> condition (per level) -> mean over trials."""
    out: dict[str, dict[str, float | None]] = {}
    for measure in ("conflict_resolution_time_s", "robot_responsibility"):
        cells: dict[str, list[float]] = {}
        for r in results:
            key = r["condition"] if r.get("level") is None else f"{r['level']}:{r['condition']}"
            if math.isfinite(r[measure]):
                cells.setdefault(key, []).append(r[measure])
        out[measure] = {k: round(sum(v) / len(v), 4) for k, v in sorted(cells.items())}
    return out


def write_virtual_report(engine, study, out: Path, *, figures: bool = True, run: dict[str, Any]) -> dict[str, Any]:
    """The analysis report of the virtual ``study`` (a ``VirtualStudy``) under ``out``, and its manifest.

    ``run`` says what was run (it goes into the manifest); returns the summary the manifest holds.
    """
    import db
    from analysis import write_report
    from server.study.report_data import study_report

    with db.session_scope(engine) as session:
        report = study_report(session, study.study_id, figures=figures)
    paths = write_report(report, out)
    summary = {
        "virtual": True,
        "study": study.name,
        "study_id": study.study_id,
        "participants": len(study.participants),
        "trials": len(study.results),
        "frames_recorded": study.frames_recorded,
        "answers_stored": study.answers_stored,
        "cells": cell_summary(study.results),
        **run,
        "finished_at": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "report": str(paths["html"]),
    }
    (out / MANIFEST).write_text(json.dumps(summary, indent=1), encoding="utf-8")
    return summary


def run_folder(data_dir: Path | str, run: str) -> Path | None:
    """The report folder of the virtual run named ``run`` (a folder name), or None when there is none."""
    if not _RUN_NAME.match(run):
        return None
    folder = reports_dir(data_dir) / run
    return folder if (folder / MANIFEST).is_file() and (folder / "report.html").is_file() else None


def list_runs(
    data_dir: Path | str, *, source_study_id: int | None = None, source_study: str | None = None
) -> list[dict]:
    """The stored virtual runs (newest first), each its manifest plus ``run`` (its folder name); only those
    of one source study when ``source_study_id`` / ``source_study`` are given."""
    folder = reports_dir(data_dir)
    runs = []
    for path in folder.glob(f"*/{MANIFEST}") if folder.is_dir() else []:
        try:
            manifest = json.loads(path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue
        if source_study_id is not None and manifest.get("source_study_id") != source_study_id:
            continue
        if source_study is not None and manifest.get("source_study") != source_study:
            continue
        if run_folder(data_dir, path.parent.name) is not None:
            runs.append({**manifest, "run": path.parent.name})
    return sorted(runs, key=lambda m: m.get("finished_at") or "", reverse=True)
