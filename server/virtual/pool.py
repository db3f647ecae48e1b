"""Simulated trials in parallel as Ray tasks: a local Ray on this machine by default, or a cluster.

On the 2-core machine the local Ray gets ``num_cpus`` = the workers asked for and no dashboard;
``address`` joins an existing cluster instead (``ray start --head`` elsewhere).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from typing import Any

from server.virtual.evaluate import TrialSpec, run_trial


class TrialPool:
    """Runs :class:`TrialSpec` lists on Ray and returns their results in order."""

    def __init__(self, workers: int = 2, address: str | None = None) -> None:
        if not isinstance(workers, int) or not 1 <= workers <= 512:
            raise ValueError(f"workers must be an integer in [1, 512], got {workers!r}")
        import ray

        self._ray = ray
        self.workers = workers
        self._owned = False
        if not ray.is_initialized():
            if address:
                ray.init(address=address, include_dashboard=False, log_to_driver=False)
            else:
                ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, configure_logging=False)
            self._owned = True
        self._task = ray.remote(num_cpus=1)(run_trial)

    def map(
        self,
        specs: Sequence[TrialSpec],
        on_done: Callable[[int, int], None] | None = None,
        *,
        keep_frames: bool = False,
    ) -> list[dict[str, Any]]:
        """Results of ``specs`` in their order; ``on_done(done, total)`` after each finished trial."""
        ray = self._ray
        refs = [self._task.remote(spec, keep_frames) for spec in specs]
        index = {ref: i for i, ref in enumerate(refs)}
        out: list[dict[str, Any] | None] = [None] * len(refs)
        pending = list(refs)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for ref in ready:
                out[index[ref]] = ray.get(ref)
            if on_done is not None:
                on_done(len(refs) - len(pending), len(refs))
        return [r for r in out if r is not None]

    def close(self) -> None:
        if self._owned:
            self._ray.shutdown()
            self._owned = False

    def __enter__(self) -> TrialPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def add_ray_arguments(parser) -> None:
    """The Ray options every command that runs simulated trials takes."""
    parser.add_argument("--workers", type=int, default=2, help="local Ray CPUs (default 2)")
    parser.add_argument("--ray-address", default=None, help="join an existing Ray cluster instead of a local Ray")


def progress_bar(label: str, out=sys.stderr) -> Callable[[int, int], None]:
    """A one-line terminal progress bar for :meth:`TrialPool.map`."""

    def show(done: int, total: int) -> None:
        width = 30
        filled = int(width * done / max(total, 1))
        out.write(f"\r{label} [{'#' * filled}{'.' * (width - filled)}] {done}/{total} trials")
        if done == total:
            out.write("\n")
        out.flush()

    return show
