"""A Dask client for a run: connect to a scheduler, or start a LocalCluster and always
close it (no orphan worker processes, whatever the run raises)."""

from __future__ import annotations

import contextlib
import importlib.util
import os
import sys
from collections.abc import Iterator


def require_distributed():  # noqa: ANN201 (the dask.distributed module)
    """dask.distributed, or an ImportError that says how to get it."""
    try:
        import distributed
    except ImportError:
        raise ImportError(
            "amrstitch.distributed needs Dask's distributed scheduler: "
            "pip install 'amrstitch[dask]' (or pip install distributed)"
        ) from None
    return distributed


class SchedulerUnreachable(ConnectionError):
    """The scheduler address given could not be reached in time."""


@contextlib.contextmanager
def dask_client(
    scheduler: str | None = None,
    workers: int | None = None,
    timeout: float = 10.0,
    threads_per_worker: int = 1,
    memory_limit: str | int = "auto",
    quiet: bool = False,
) -> Iterator[object]:
    """Yield a distributed.Client.

    scheduler: address of a running scheduler ("tcp://host:8786"); otherwise a
    LocalCluster of `workers` processes (default: one per two cores, at least 1) is
    started here and closed when the block ends, also on errors and Ctrl-C.
    timeout: seconds to wait for the scheduler before SchedulerUnreachable.
    """
    dd = require_distributed()
    if scheduler and workers:
        raise ValueError("give a scheduler address or a number of workers, not both")
    if scheduler:
        try:
            client = dd.Client(scheduler, timeout=timeout)
        except (OSError, TimeoutError) as e:
            raise SchedulerUnreachable(
                f"cannot reach the Dask scheduler at {scheduler} within {timeout:g} s ({e}); "
                "is it running, and is the address (tcp://host:port) right?"
            ) from None
        try:
            _announce(client, f"scheduler {scheduler}", quiet, remote=True)
            yield client
        finally:
            client.close()
        return
    n = workers if workers else max(1, (os.cpu_count() or 2) // 2)
    cluster = client = None
    try:
        cluster = dd.LocalCluster(
            n_workers=n,
            threads_per_worker=threads_per_worker,
            processes=True,
            memory_limit=memory_limit,
            dashboard_address=":0",  # a free port: never collide with another cluster
        )
        client = dd.Client(cluster)
        _announce(client, f"LocalCluster of {n} worker processes", quiet)
        yield client
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def _has_dashboard() -> bool:
    return importlib.util.find_spec("bokeh") is not None


def _announce(client: object, what: str, quiet: bool, remote: bool = False) -> None:
    if quiet:
        return
    link = client.dashboard_link if remote or _has_dashboard() else None
    dash = f"dashboard {link}" if link else "no dashboard (pip install bokeh for one)"
    print(f"amrstitch: {what}; {dash}", file=sys.stderr, flush=True)
