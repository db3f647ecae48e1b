"""Suite-wide settings: the controller suites run on one torch thread so results do not depend on cores.

Under pytest-xdist (``make test`` runs ``-n 2 --dist loadgroup``) each test module is one group, sent
whole to one worker in its order, so its module-scoped servers, browsers and databases are built once and
tests that build on an earlier one's data still find it. The modules that talk Cyclone DDS on loopback
share one group: they run one after another, never two domains' traffic at once. So do the browser
modules: one Chromium and its live study server at a time, whose trials run on the wall clock. Each
worker is its own pytest session, so the PostgreSQL leg works in its own scratch database
(``tests.db.fixtures.postgres_url``) and the workers never share tables.

The groups are drawn from node ids by a scheduler of our own: xdist's ``xdist_group`` marks rename node
ids, which pytest 9 no longer lets a plugin do, so those marks would be silently ignored.
"""

from functools import cache
from pathlib import Path

import torch

torch.set_num_threads(1)

ROOT = Path(__file__).resolve().parent.parent
DDS_HELPERS = "tests.controller.dds_peer"


@cache
def xdist_group(path: str) -> str:
    """The group of the test module at ``path`` (relative to the repository, as in node ids)."""
    if path.startswith("tests/browser/"):
        return "browser"
    source = ROOT / path
    if source.suffix == ".py" and source.is_file() and DDS_HELPERS in source.read_text(encoding="utf-8"):
        return "dds"
    return path


def pytest_xdist_make_scheduler(config, log):
    if config.getoption("dist") != "loadgroup":
        return None
    from xdist.scheduler import LoadScopeScheduling

    class ModuleGroups(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return xdist_group(nodeid.split("::")[0])

    return ModuleGroups(config, log)
