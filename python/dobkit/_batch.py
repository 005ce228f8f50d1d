"""Batches in chunks: locally with progress, or on a Dask cluster, gathered in run order.

A batch of runs is cut into chunks of consecutive runs; each chunk is one call of dobkit's
own Rust batch (rayon threads), locally or on a ``dask.distributed`` worker. Every run is
computed by the same sequential code whatever the chunk it is in, so the gathered arrays
are bit-identical to one local batch. The loop and robot batches supply ``run_chunk``, a
module-level function (what a worker can unpickle) of a chunk's slice of the inputs.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from dobkit._args import integer
from dobkit.exceptions import DobkitError, InvalidValueError


@dataclass(frozen=True)
class Chunk:
    """Runs ``start .. stop - 1`` of a batch."""

    start: int
    stop: int


def chunks(n_runs: int, chunk_size: int | None, client: Any) -> list[Chunk]:
    """The batch's chunks: ``chunk_size`` runs each (the last may be shorter).

    By default one chunk locally, and four per worker on a cluster (so that a slow worker
    holds up a quarter of its share, not all of it).
    """
    if chunk_size is None:
        if client is None:
            size = n_runs
        else:
            workers = max(1, len(client.scheduler_info().get("workers", {})))
            size = math.ceil(n_runs / (4 * workers))
    else:
        size = integer(chunk_size, "chunk_size")
        if size < 1:
            raise InvalidValueError(f"chunk_size must be >= 1, got {chunk_size}")
    size = max(1, size)
    return [Chunk(i, min(i + size, n_runs)) for i in range(0, n_runs, size)]


def check_on_error(on_error: Any) -> None:
    """``on_error`` is one of the policies (checked before any run is sent to a cluster)."""
    if on_error not in ("raise", "nan"):
        raise InvalidValueError(f"on_error must be 'raise' or 'nan', got {on_error!r}")


def progress_callback(progress: Any, total: int) -> Callable[[int], None] | None:
    """``progress`` as a function of the runs done.

    ``progress`` is None, a callable ``f(done, total)``, or True for a tqdm bar (tqdm must
    be installed).
    """
    if progress is None or progress is False:
        return None
    if progress is True:
        try:
            from tqdm.auto import tqdm
        except ImportError:
            raise ImportError(
                "progress=True shows a tqdm bar: install tqdm, or pass a callable "
                "progress(done, total)"
            ) from None
        bar = tqdm(total=total, unit="run")

        def update(done: int) -> None:
            bar.update(done - bar.n)
            if done >= total:
                bar.close()

        return update
    if callable(progress):
        return lambda done: progress(done, total)
    raise TypeError(
        f"progress must be True, None or a callable f(done, total), got {type(progress).__name__}"
    )


def run(
    run_chunk: Callable[..., dict[str, Any]],
    args: Callable[[Chunk], tuple[Any, ...]],
    n_runs: int,
    *,
    client: Any = None,
    chunk_size: int | None = None,
    progress: Any = None,
    gather: bool = True,
) -> tuple[np.ndarray, dict[str, Any], list[str]]:
    """Runs the batch chunk by chunk: ``run_chunk(*args(chunk))`` returns the core's dict.

    Returns ``(t, signals, status)`` with the signals stacked over the runs in run order
    (dask arrays when ``gather`` is False on a cluster).
    """
    parts = chunks(n_runs, chunk_size, client)
    report = progress_callback(progress, n_runs)
    if client is None:
        if not gather:
            raise InvalidValueError("gather=False keeps results on a Dask cluster: give client=")
        results = []
        done = 0
        for c in parts:
            results.append(_renumbered(run_chunk, args(c), c.start))
            done += c.stop - c.start
            if report:
                report(done)
        return _stack(results)
    futures = [client.submit(_renumbered, run_chunk, args(c), c.start, pure=False) for c in parts]
    if report:
        from distributed import as_completed

        size = {f.key: c.stop - c.start for f, c in zip(futures, parts, strict=True)}
        done = 0
        for f in as_completed(futures):
            done += size[f.key]
            report(done)
    if gather:
        return _stack(client.gather(futures))
    return _distributed(client, futures, parts)


def _renumbered(run_chunk: Callable[..., dict[str, Any]], args: tuple[Any, ...], start: int) -> Any:
    """``run_chunk(*args)``, its errors' ``run i`` (the index in the chunk) made the batch's."""
    try:
        return run_chunk(*args)
    except (DobkitError, TypeError) as e:
        m = re.match(r"run (\d+): ", str(e))
        if m is None or start == 0:
            raise
        raise type(e)(f"run {int(m.group(1)) + start}: {str(e)[m.end() :]}") from None


def _stack(results: Sequence[dict[str, Any]]) -> tuple[np.ndarray, dict[str, Any], list[str]]:
    """The chunks' dicts as one: arrays concatenated over the runs, in chunk order."""
    first = results[0]
    names = [k for k in first if k not in ("t", "status")]
    if len(results) == 1:
        signals = {k: first[k] for k in names}
    else:
        signals = {k: np.concatenate([r[k] for r in results], axis=0) for k in names}
    status = [s for r in results for s in r["status"]]
    return np.asarray(first["t"], dtype=float), signals, status


def _distributed(
    client: Any, futures: list[Any], parts: list[Chunk]
) -> tuple[np.ndarray, dict[str, Any], list[str]]:
    """The signals as dask arrays over the workers' chunks.

    Only ``t``, the status and one chunk's shapes come back to the client.
    """
    import dask
    import dask.array as da

    head = futures[0].result()
    names = [k for k in head if k not in ("t", "status")]
    status = [s for r in client.gather([client.submit(_status, f) for f in futures]) for s in r]
    pick = dask.delayed(_pick, pure=True)
    signals = {}
    for name in names:
        shape_tail = np.shape(head[name])[1:]
        blocks = [
            da.from_delayed(pick(f, name), shape=(c.stop - c.start, *shape_tail), dtype=float)
            for f, c in zip(futures, parts, strict=True)
        ]
        signals[name] = da.concatenate(blocks, axis=0)
    return np.asarray(head["t"], dtype=float), signals, status


def _pick(result: dict[str, Any], name: str) -> Any:
    return result[name]


def _status(result: dict[str, Any]) -> list[str]:
    return list(result["status"])
