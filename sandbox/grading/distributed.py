"""The Dask backend of ``sandbox grade-batch``: the same batch, across a cluster.

Why Dask and not Ray: Dask's distributed scheduler is a pip-installable pure-Python package that
runs plain functions on plain arguments, starts a local cluster on loopback in a second, and
re-runs the tasks of a worker that dies on the others. Ray brings its own object store, raylet
binaries and dashboard for a job that is, here, a few hundred independent function calls.

Only the client writes files: each result is saved (atomically) by :func:`..batch.grade_batch`
as it arrives, once per submission, so a worker killed mid-task loses nothing — the scheduler
hands its task to another worker — and nothing is recorded twice. Each task's key is the job's
digest, so a resubmitted job is the same task to the scheduler.
"""

from __future__ import annotations

from typing import Callable, Sequence

from .grade import GradingError

__all__ = ["CONNECT_TIMEOUT", "run_on_dask"]

CONNECT_TIMEOUT = 5.0  # [s] to reach a scheduler given by address before saying it cannot be reached


def _connect(client_class, scheduler: str):
    """A client of the scheduler at ``scheduler``; one line (GradingError) when it cannot be reached."""
    try:
        return client_class(scheduler, timeout=CONNECT_TIMEOUT)
    except (ValueError, TypeError) as exc:
        raise GradingError(f"--scheduler {scheduler}: expected a Dask scheduler address like tcp://HOST:8786 "
                           f"({' '.join(str(exc).split())})") from None
    except (OSError, TimeoutError) as exc:
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise GradingError(f"--scheduler {scheduler}: expected a reachable Dask scheduler, none answered "
                           f"within {CONNECT_TIMEOUT:g} s ({reason})") from None


def run_on_dask(grade_job: Callable[..., dict], jobs: Sequence, args: tuple, finish: Callable[[dict], None],
                scheduler: str | None = None, workers: int = 2) -> None:
    """Grade ``jobs`` (``grade_job(lab, job, *rest)`` each, with ``args = (lab, *rest)``) on the Dask
    cluster at ``scheduler`` (e.g. tcp://10.0.0.5:8786), or on a local cluster of ``workers``
    processes bound to 127.0.0.1 when none is given."""
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise GradingError("--backend dask: the dask[distributed] package is not installed "
                           "(pip install 'sandbox[cluster]')") from None
    cluster = None
    if scheduler is None:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, worker_dashboard_address=None)
        client = Client(cluster)
    else:
        client = _connect(Client, scheduler)
    try:
        lab_name, *rest = args
        futures = [client.submit(grade_job, lab_name, job, *rest, key=f"grade-{job.name}-{job.key[:16]}",
                                 pure=False, retries=2) for job in jobs]
        seen: set[str] = set()
        for future in as_completed(futures):
            record = future.result()
            if record["submission"] in seen:  # never record one submission twice
                continue
            seen.add(record["submission"])
            finish(record)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
