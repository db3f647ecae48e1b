"""Suite-wide settings: the controller suites run on one torch thread so results do not depend on cores.

Under pytest-xdist (``make test`` runs ``-n 2 --dist loadgroup``) each test module is one group, so its
module-scoped servers, browsers and databases are built once, on one worker. The modules that talk Cyclone
DDS on loopback share one group: they run one after another, never two domains' traffic at once. So do
the browser modules: one Chromium and its live study server at a time, whose trials run on the wall clock. Each
worker is its own pytest session, so the PostgreSQL leg works in its own scratch database
(``tests.db.fixtures.postgres_url``) and the workers never share tables.
"""

import pytest
import torch

torch.set_num_threads(1)

DDS_HELPERS = "tests.controller.dds_peer"


def _uses_dds(module) -> bool:
    return any(getattr(value, "__module__", None) == DDS_HELPERS for value in vars(module).values())


def pytest_collection_modifyitems(config, items):
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        module = getattr(item, "module", None)
        path = item.nodeid.split("::")[0]
        if path.startswith("tests/browser/"):
            group = "browser"
        elif module is not None and _uses_dds(module):
            group = "dds"
        else:
            group = path
        item.add_marker(pytest.mark.xdist_group(group))
