"""Batch analysis of whole motion libraries on Dask: resumable, with failures isolated.

``batch(paths, out)`` analyses every BVH take under ``paths`` on a Dask cluster and writes one
Parquet file per take into the result store ``out``; ``load_batch(out)`` reads the store back
into library objects. The schema and layout are documented in ``docs/batch.md``.

Dask and pyarrow are optional (``pip install "keyposes[dask]"``) and imported only inside the
functions that need them, so ``import keyposes`` never imports them.

``keyposes.batch`` is the function (the package re-exports it); this package's modules are
reached as ``keyposes.batch.store`` and so on (``from keyposes.batch.store import Store``):

* ``settings``: the run's complete settings (user values over the library defaults), checked
  once by a dry run before any take;
* ``inputs``: paths, folders and glob patterns expanded; content hashes;
* ``worker``: one take analysed on a worker, never raising for a bad take;
* ``store``: the store's layout, schemas, lock and atomic records;
* ``runner``: :func:`batch`, the cluster and the takes in flight;
* ``results``: :func:`load_batch` and the result types.

Design, in one paragraph: the client expands the paths, hashes each file (sha256 of its bytes)
and skips takes whose stored record has the same hash and settings. For the others it reads the
bytes and sends them to a worker (so a remote cluster needs the keyposes package, not the
files), the worker parses and analyses them and returns small arrays, and the client writes the
record atomically (temporary name in the same folder, fsync, ``os.replace``). A take whose
analysis raises, or whose worker dies, becomes an error record; the other takes go on.
"""

from keyposes.batch.results import BatchResults, BatchSummary, TakeError, TakeResult, load_batch
from keyposes.batch.runner import batch
from keyposes.exceptions import StoreBusyError

__all__ = [
    "BatchResults",
    "BatchSummary",
    "StoreBusyError",
    "TakeError",
    "TakeResult",
    "batch",
    "load_batch",
]
