"""A study's virtual study from the console: start it, follow it, read its report (all VIRTUAL, never real data).

- ``GET /api/studies/{id}/virtual-study``: whether the study can be simulated (else why), the notes on what
  the simulation adapts, the form's limits and response models, this study's latest job (phase, done/total
  trials, error) and its earlier virtual runs;
- ``POST /api/studies/{id}/virtual-study``: start one (202); 409 while another runs on this server, or
  when the study cannot be simulated; 422 names the field and its range;
- ``GET /console/virtual-runs/{run}/report`` shows a run's report, ``.../report.html`` downloads it.

The job runs off the request loop (``server.virtual.jobs``) and stops with the app; its study lives in the
virtual database (``server.virtual.store``), which no real-data export reads.
"""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Request, status
from fastapi.responses import FileResponse, Response

from server.errors import ConflictError
from server.routes.deps import CurrentExperimenter, ServicesDep, ServiceSlot, SessionDep, identify, login_redirect
from server.schemas import DbId
from server.virtual import jobs, store
from server.virtual.definition import virtual_source
from server.virtual.response_models import DESCRIPTIONS

KEY = "virtual_jobs"
_JOBS = ServiceSlot(KEY)
RUN_FIELDS = (
    "run",
    "study",
    "participants",
    "trials",
    "seed",
    "traversals",
    "response_model",
    "answers_stored",
    "finished_at",
    "started_by",
)


def virtual_jobs(services) -> jobs.VirtualJobs:
    """The server's virtual-study runner, made on first use."""
    workers = services.settings.virtual_workers or jobs.WORKERS
    return _JOBS.get(services, lambda: jobs.VirtualJobs(services.settings.data_dir, workers=workers))


router = APIRouter(tags=["virtual studies"], lifespan=_JOBS.lifespan)


def _off(services) -> str | None:
    if services.settings.virtual_workers == 0:
        return "virtual studies are turned off on this server (HALLWAY_VIRTUAL_WORKERS=0)"
    return None


@router.get("/api/studies/{study_id}/virtual-study")
def virtual_study_status(
    study_id: DbId, _: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> dict[str, Any]:
    """What the study page's virtual-study panel shows."""
    source = virtual_source(session, study_id)
    runner = virtual_jobs(services)
    latest, running = runner.latest(study_id), runner.running()
    traversals = source.definition.traversals_per_trial if source.definition else None
    runs = store.list_runs(services.settings.data_dir, source_study_id=study_id, source_study=source.name)
    return {
        "study_id": study_id,
        "study": source.name,
        "supported": source.definition is not None and _off(services) is None,
        "reason": source.reason or _off(services),
        "notes": source.notes,
        "response_models": list(jobs.response_models()),
        "response_model_descriptions": dict(DESCRIPTIONS),
        "limits": {"participants": jobs.PARTICIPANTS, "traversals": jobs.TRAVERSALS, "seed": jobs.SEED},
        "defaults": {"participants": 6, "traversals": traversals, "seed": 0, "response_model": "skip"},
        "job": latest.as_dict() if latest else None,
        "busy": running.as_dict() if running and running.study_id != study_id else None,
        "runs": [{key: run.get(key) for key in RUN_FIELDS} for run in runs],
    }


@router.post("/api/studies/{study_id}/virtual-study", status_code=status.HTTP_202_ACCEPTED)
def start_virtual_study(
    study_id: DbId, body: jobs.VirtualStudyRequest, who: CurrentExperimenter, session: SessionDep, services: ServicesDep
) -> dict[str, Any]:
    """Run the study's protocol with ``participants`` simulated people in the background (one at a time)."""
    source = virtual_source(session, study_id)
    if _off(services):
        raise ConflictError(_off(services))
    if source.definition is None:
        raise ConflictError(f"{source.name} cannot be simulated: {source.reason}")
    job = virtual_jobs(services).start(
        study_id=study_id, study_name=source.name, definition=source.definition, request=body, actor=who.actor
    )
    return job.as_dict()


def _report_file(services, run: str):
    folder = store.run_folder(services.settings.data_dir, run)
    if folder is None:
        raise HTTPException(status.HTTP_404_NOT_FOUND, {"message": f"virtual run {run!r} does not exist"})
    return folder / "report.html"


@router.get("/console/virtual-runs/{run}/report", include_in_schema=False, name="virtual_report_page")
def virtual_report_page(run: str, request: Request, session: SessionDep, services: ServicesDep) -> Response:
    """The virtual run's analysis report (its page says VIRTUAL STUDY at the top)."""
    if identify(session, request)[0] is None:
        return login_redirect(request)
    return FileResponse(_report_file(services, run), media_type="text/html")


@router.get("/console/virtual-runs/{run}/report.html", include_in_schema=False, name="virtual_report_download")
def virtual_report_download(run: str, _: CurrentExperimenter, services: ServicesDep) -> FileResponse:
    """The same report as a file (simulated participants only: nothing personal is in it)."""
    return FileResponse(_report_file(services, run), media_type="text/html", filename=f"virtual-{run}_report.html")
