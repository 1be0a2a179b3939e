"""The tiles of a tiled inspection as Dask tasks: on a local cluster of worker processes, or on
any Dask scheduler (``dask[distributed]``, the optional extra ``scaffscan[dask]``)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from scaffscan.errors import InvalidInputError, MissingDependencyError
from scaffscan.pipeline._inspect import Extracted
from scaffscan.pipeline._tiled import Runner, TileJob, inspect_tile

__all__ = ["dask_runner"]


def _distributed() -> Any:
    try:
        import distributed
    except ImportError as exc:
        raise MissingDependencyError(
            "--workers and --scheduler run the tiles on Dask, which is not installed: "
            "pip install 'scaffscan[dask]'"
        ) from exc
    return distributed


def dask_runner(*, workers: int | None = None, scheduler: str | None = None) -> Runner:
    """A runner (see :func:`scaffscan.pipeline.inspect_tiled`) sending each tile to Dask.

    Parameters
    ----------
    workers : int, optional
        Start a local cluster of this many worker processes (one thread each) for the run.
    scheduler : str, optional
        The address of a running Dask scheduler (``tcp://HOST:PORT``); its workers must have
        scaffscan installed and read the tiles' folder (``spill``) at the same path.

    Exactly one of them is given. The tiles' results are gathered in the tiles' order, so the
    report is the one a single process writes.
    """
    if (workers is None) == (scheduler is None):
        raise InvalidInputError(
            "give --workers N (a local cluster) or --scheduler ADDRESS, not both"
        )
    if workers is not None and workers < 1:
        raise InvalidInputError(f"--workers must be at least 1; got {workers}")
    if scheduler is not None and "://" not in scheduler:
        raise InvalidInputError(
            f"--scheduler {scheduler}: expected a scheduler address such as tcp://HOST:8786"
        )

    def run(jobs: Sequence[TileJob]) -> list[tuple[Extracted | None, int]]:
        dd = _distributed()
        if workers is not None:
            cluster = dd.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0"
            )
            client = dd.Client(cluster)
        else:
            cluster = None
            try:
                client = dd.Client(scheduler, timeout="30s")
            except OSError as exc:
                raise InvalidInputError(
                    f"--scheduler {scheduler}: no Dask scheduler answered ({exc}); start one "
                    "with `dask scheduler` and workers with `dask worker ADDRESS`"
                ) from exc
        try:
            futures = client.map(inspect_tile, list(jobs), pure=False)
            out: list[tuple[Extracted | None, int]] = client.gather(futures)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        return out

    return run
