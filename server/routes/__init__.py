"""The route registry: every module named in ``ROUTERS`` exposes an APIRouter called ``router``.

``server.app.create_app`` includes them in this order. To add a resource (an export, a report page, a
view), write ``server/routes/<name>.py`` with its ``router`` and add its module name here; protect it
with ``server.routes.deps.CurrentExperimenter``. JSON routes live under ``/api``; pages outside it.
"""

ROUTERS: tuple[str, ...] = (
    "server.routes.auth",
    "server.routes.studies",
    "server.routes.participants",
    "server.routes.tablet_pairing",
    "server.routes.trials",
    "server.routes.robot",
    "server.routes.live_sockets",
    "server.routes.viewer",
    "server.routes.exports",
    "server.routes.report",
    "server.routes.audit",
    "server.routes.tablet_api",
    "server.routes.distraction_materials",
    "server.routes.distraction_phone",
    "server.routes.dashboard",
    "server.routes.study_builder",
    "server.routes.virtual_studies",
    "server.routes.pages",
)
