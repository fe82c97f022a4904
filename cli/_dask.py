"""Scheduler choice for the commands (the library itself never names one)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterator

from ._common import fail


@contextlib.contextmanager
def dask_context(workers: int | None = None, scheduler: str | None = None) -> Iterator[None]:
    """Run the block on the scheduler the user asked for.

    Parameters
    ----------
    workers : int, optional
        Threads of the local threaded scheduler (default: dask's, one per core).
    scheduler : str, optional
        Address of a running ``dask.distributed`` scheduler (``tcp://host:8786``) or a
        scheduler file (``*.json``), e.g. one started by dask-jobqueue on a cluster.
    """
    if workers is not None and workers < 1:
        raise fail(f"--workers: need at least 1, got {workers}")
    if scheduler:
        from distributed import Client

        try:
            if scheduler.endswith(".json"):
                client = Client(scheduler_file=scheduler, timeout="30s")
            else:
                client = Client(scheduler, timeout="30s")
        except (OSError, ValueError, TimeoutError) as exc:
            raise fail(f"--scheduler: cannot connect to {scheduler} ({exc})") from None
        try:
            yield
        finally:
            client.close()
        return
    if workers is None:
        yield
        return
    import dask

    with dask.config.set(scheduler="threads", num_workers=int(workers)):
        yield
