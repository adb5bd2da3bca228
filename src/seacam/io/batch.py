"""The resumable batch runner every command that works through many items uses.

A batch is a list of :class:`Item` (a name, a payload) and one pure function
``work(context, payload, previous) -> (rows of table 1, rows of table 2, ...)``. Rows go
into CSV tables (:class:`Table`), in item order. The run's state is two files beside the
first table: the manifest (:mod:`seacam.io.manifest`, written before the first item and
rewritten as the run goes) and a journal ``<out>.journal.jsonl`` that gets each finished
item's rows as one appended line the moment it finishes. The tables are rewritten
atomically from the journal at most once a second and at the end, so a killed run loses
no finished item (the journal has it) and a rerun repeats none.

- A bad item (``work`` raises :class:`~seacam.errors.SeacamError`) is reported on stderr
  and skipped; a rerun tries it again.
- A rerun with other settings than the manifest's is refused (exit 2, naming the
  option); ``force`` starts over.
- Order: items of one ``chain`` run one after the other in list order and each gets the
  rows of the chain's previous finished item as ``previous`` (tracking a sequence);
  items without a chain are independent (``previous`` is None) and may run in parallel.
  So results do not depend on where items run.
- Where items run: in this process, one after the other (default: no cluster, no extra
  process); on a ``dask.distributed`` ``LocalCluster(n_workers=N, threads_per_worker=1)``
  (``workers=N``); or on an existing Dask cluster (``scheduler=ADDRESS``; its workers must
  import seacam and read the inputs). Same rows, same order, whichever.
- Progress: a bar on stderr when it is a terminal and there is more than one item to do.
- Ctrl-C: the tables and the manifest (status ``interrupted``) are written, then
  :class:`BatchInterrupted` (a KeyboardInterrupt) says how far it got.
"""

from __future__ import annotations

import contextlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from seacam.errors import BadInputError, SeacamError
from seacam.io.atomic import atomic_write_text
from seacam.io.jsonfile import dumps_json, to_jsonable
from seacam.io.manifest import Manifest, check_same_settings, manifest_path, read_manifest
from seacam.io.tables import csv_cells, csv_text

__all__ = ["Item", "ItemResult", "Table", "BatchOptions", "BatchResult", "BatchInterrupted", "run_batch", "journal_path",
           "check_batch_options"]

_WRITE_EVERY_S = 1.0

Rows = tuple  # one list of rows (each a list of CSV cells, str) per table


@dataclass(frozen=True)
class Item:
    """One unit of work: ``name`` (unique, e.g. the image's path), what ``work`` gets
    (``payload``) and the ``chain`` it belongs to (None: independent)."""

    name: str
    payload: Any = None
    chain: str | None = None


@dataclass(frozen=True)
class ItemResult:
    """What ``work`` may return instead of bare rows: the rows per table and ``info``, a
    JSON-able dict about the item (kept in the journal: a resumed item has it too)."""

    rows: tuple
    info: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Table:
    """A CSV output: its path and header."""

    path: Path
    header: list[str]


@dataclass(frozen=True)
class BatchOptions:
    """Where and how a batch runs: ``workers`` (a local Dask cluster of that many
    single-thread processes), ``scheduler`` (an existing Dask cluster's address), ``force``
    (start over), ``progress`` (a bar on stderr), ``label`` (its name and the table's kind
    in messages)."""

    workers: int | None = None
    scheduler: str | None = None
    force: bool = False
    progress: bool = True
    label: str = "batch"


@dataclass
class BatchResult:
    """``rows``: the rows (CSV cells) per table of each item of this batch that is done,
    resumed or new, in item order; ``failed``: {"file": name, "error": text} of this run;
    ``resumed``: items taken from the earlier run; ``new``: names done in this run;
    ``info``: the :class:`ItemResult` info of each done item, in item order."""

    tables: list[Table]
    rows: dict[str, Rows]
    info: dict[str, dict] = field(default_factory=dict)
    failed: list[dict] = field(default_factory=list)
    resumed: int = 0
    new: list[str] = field(default_factory=list)

    def records(self, table: int = 0) -> list[dict[str, str]]:
        """The rows of one table as dicts (header -> cell text), in item order."""
        header = self.tables[table].header
        return [dict(zip(header, row)) for rows in self.rows.values() for row in rows[table]]


class BatchInterrupted(KeyboardInterrupt):
    """Ctrl-C in a batch: how many of its items are done (kept for the rerun)."""

    def __init__(self, done: int, total: int):
        super().__init__(f"interrupted; {done} of {total} items done, rerun to resume")
        self.done = done
        self.total = total


def journal_path(out: Path) -> Path:
    """The journal of finished items beside the first output: ``<out>.journal.jsonl``."""
    out = Path(out)
    return out.with_name(out.name + ".journal.jsonl")


def check_batch_options(options: BatchOptions) -> None:
    """``--workers`` at least 1, and not with ``--scheduler``."""
    if options.workers is not None and options.scheduler is not None:
        raise BadInputError("--workers", "give --workers or --scheduler, not both")
    if options.workers is not None and not 1 <= options.workers <= 1024:
        raise BadInputError("--workers", f"must be 1 to 1024, got {options.workers}")
    if options.scheduler is not None and not options.scheduler.strip():
        raise BadInputError("--scheduler", "give the scheduler's address, e.g. tcp://host:8786")


# --------------------------------------------------------------------------- the run state
def _read_journal(path: Path, tables: list[Table]) -> dict[str, tuple[Rows, dict]]:
    """Finished items of an earlier run, in the order they finished. A last line cut short
    (the run was killed while writing it) is that item not finished."""
    done: dict[str, tuple[Rows, dict]] = {}
    if not path.is_file():
        return done
    lines = path.read_bytes().split(b"\n")
    for number, line in enumerate(lines, start=1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line.decode("utf-8"))
            name, rows, info = entry["item"], entry["rows"], entry.get("info", {})
            if len(rows) != len(tables) or any(len(row) != len(table.header)
                                               for table, group in zip(tables, rows) for row in group):
                raise ValueError("rows do not fit the tables")
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            if number >= len(lines) - 1:  # the torn last line of a killed run
                break
            raise BadInputError("--out", "unreadable journal line (use --force to start over)",
                                f"{path}:{number}") from None
        done[str(name)] = (tuple([[str(cell) for cell in row] for row in group] for group in rows), info)
    return done


def _start(tables: list[Table], manifest: Manifest, options: BatchOptions) -> dict[str, tuple[Rows, dict]]:
    """Check the earlier run (if any) against this one; return its finished items (none
    with ``force``). Reads only."""
    out = tables[0].path
    journal = journal_path(out)
    for table in tables:
        if table.path.is_dir():
            raise BadInputError("--out", "is a folder, not a table file", str(table.path))
    if options.force:
        return {}
    previous = read_manifest(manifest_path(out))
    existing = [t.path for t in tables if t.path.exists()]
    if previous is None:
        if existing:
            raise BadInputError("--out", f"{existing[0]} exists and is not a {options.label} table of an earlier "
                                         "run (use --force to overwrite)")
        return {}
    check_same_settings(previous, manifest, str(manifest_path(out)))
    done = _read_journal(journal, tables)
    if not done and any(t.path.is_file() and t.path.stat().st_size > len(",".join(t.header)) + 1 for t in tables):
        raise BadInputError("--out", f"{existing[0]} has rows but no journal of the run that wrote them "
                                     "(use --force to start over)")
    return done


class _State:
    """Finished items, the journal and the table and manifest writes."""

    def __init__(self, tables, manifest, finished, items):
        self.tables = tables
        self.manifest = manifest
        self.done = {name: rows for name, (rows, _) in finished.items()}
        self.info = {name: info for name, (_, info) in finished.items()}
        self.current = [item.name for item in items]
        current = set(self.current)
        # items of the earlier run that this one does not list stay, before this run's
        self.kept = [name for name in self.done if name not in current]
        self.journal = journal_path(tables[0].path)
        self.last_write = -float("inf")

    def add(self, name: str, rows: Rows, info: dict) -> None:
        self.done[name] = rows
        self.info[name] = info
        line = dumps_json({"item": name, "rows": rows, "info": info}, indent=None) + "\n"
        with self.journal.open("a", encoding="utf-8") as stream:  # one write: an item is all there or torn
            stream.write(line)
        if time.monotonic() - self.last_write >= _WRITE_EVERY_S:
            self.write()

    def ordered(self) -> list[str]:
        return self.kept + [name for name in self.current if name in self.done]

    def write(self, status: str = "running") -> None:
        order = self.ordered()
        for index, table in enumerate(self.tables):
            atomic_write_text(table.path, csv_text(table.header, [row for name in order
                                                                  for row in self.done[name][index]]))
        self.manifest.status = status
        self.manifest.n_done = sum(name in self.done for name in self.current)
        self.manifest.write(manifest_path(self.tables[0].path))
        self.last_write = time.monotonic()


# ----------------------------------------------------------------------------- execution
def _run_item(work: Callable, context: Any, payload: Any, previous: Rows | None) -> tuple[str, Any]:
    """``work`` on one item, its rows made CSV cells; ("error", text) for a bad item. Runs
    where the item runs (this process or a Dask worker)."""
    try:
        result = work(context, payload, previous)
    except SeacamError as error:
        return "error", str(error)
    if not isinstance(result, ItemResult):
        result = ItemResult(tuple(result))
    return "ok", (tuple([csv_cells(row) for row in group] for group in result.rows), to_jsonable(result.info))


def _previous_in_chain(items: Sequence[Item], index: int, done: dict[str, Rows]) -> Rows | None:
    """The rows of the last finished item before ``items[index]`` in its chain."""
    chain = items[index].chain
    if chain is None:
        return None
    for earlier in reversed(items[:index]):
        if earlier.chain == chain and earlier.name in done:
            return done[earlier.name]
    return None


@contextlib.contextmanager
def _dask_client(options: BatchOptions) -> Iterator[Any]:
    """A dask.distributed Client on a new local cluster or the given scheduler; None to
    run in this process."""
    import logging

    if options.workers is None and options.scheduler is None:
        yield None
        return

    from distributed import Client, LocalCluster

    if options.scheduler is not None:
        try:
            client = Client(options.scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as error:
            raise BadInputError("--scheduler", f"no Dask scheduler reached at {options.scheduler!r}: {error}") from None
        try:
            yield client
        finally:
            client.close()
        return
    with LocalCluster(n_workers=options.workers, threads_per_worker=1, processes=True, dashboard_address=None,
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        yield client


def run_batch(items: Sequence[Item], work: Callable[[Any, Any, Rows | None], Sequence], context: Any,
              tables: list[Table], manifest: Manifest, options: BatchOptions = BatchOptions()) -> BatchResult:
    """Run ``work(context, item.payload, previous)`` on every item not done by an earlier
    run of the same outputs and settings; see the module docstring.

    ``work`` returns one sequence of rows per table (values; floats written as ``repr``) and
    must be a module-level function (it is pickled to Dask workers, as is ``context``).
    ``previous`` is the rows (CSV cells, str) of the chain's previous finished item.
    """
    check_batch_options(options)
    tables = [Table(Path(t.path), list(t.header)) for t in tables]
    names = [item.name for item in items]
    if len(set(names)) != len(names):
        duplicate = next(n for n in names if names.count(n) > 1)
        raise BadInputError("IMAGES", f"{duplicate} is given twice")
    manifest.inputs = names
    manifest.outputs = [str(t.path) for t in tables]
    finished = _start(tables, manifest, options)
    with _dask_client(options) as client:  # reached (or started) before any file is touched
        return _run(items, work, context, tables, manifest, options, client, finished)


def _run(items, work, context, tables, manifest, options, client, finished) -> BatchResult:
    """:func:`run_batch` once its inputs are checked and its executor is up."""
    names = [item.name for item in items]
    if options.force:
        journal_path(tables[0].path).unlink(missing_ok=True)
    state = _State(tables, manifest, finished, items)
    done = state.done
    resumed = sum(name in done for name in names)
    todo = [i for i, item in enumerate(items) if item.name not in done]
    failed: list[dict] = []
    new: list[str] = []
    state.write()  # the manifest (and the tables as they stand) before the first item

    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    console = Console(stderr=True, soft_wrap=True)

    def finish(index: int, outcome: tuple[str, Any]) -> None:
        kind, value = outcome
        name = items[index].name
        if kind == "ok":
            state.add(name, *value)
            new.append(name)
        else:
            failed.append({"file": name, "error": value})
            manifest.failed = failed
            if len(items) > 1:  # a single item's failure is the caller's final error line
                console.print(f"seacam: skipped {name}: {value}", markup=False, highlight=False)

    status = "interrupted"
    try:
        with Progress(TextColumn(options.label), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn(),
                      console=console, disable=not (options.progress and console.is_terminal and len(todo) > 1)) as bar:
            task = bar.add_task(options.label, total=len(todo))
            if client is None:
                for index in todo:
                    item = items[index]
                    finish(index, _run_item(work, context, item.payload, _previous_in_chain(items, index, done)))
                    bar.advance(task)
            else:
                _run_on_dask(client, items, todo, work, context, done, finish, lambda: bar.advance(task))
        status = "done"
    except KeyboardInterrupt:
        raise BatchInterrupted(sum(n in done for n in names), len(names)) from None
    finally:
        manifest.failed = failed
        state.write(status)
    finished = [name for name in names if name in done]
    return BatchResult(tables, {n: done[n] for n in finished}, {n: state.info[n] for n in finished}, failed,
                       resumed, new)


def _run_on_dask(client, items, todo, work, context, done, finish, advance) -> None:
    """Submit the ready items (each chain's next, every independent one) and take results
    as they come; a chain's next item is submitted when its previous one is finished."""
    from distributed import as_completed

    shared = client.scatter(context, broadcast=True, hash=False)
    lanes: dict[Any, list[int]] = {}
    for index in todo:
        chain = items[index].chain
        lanes.setdefault(("chain", chain) if chain is not None else ("item", index), []).append(index)
    pending = {}

    def submit(lane) -> None:
        index = lanes[lane].pop(0)
        future = client.submit(_run_item, work, shared, items[index].payload,
                               _previous_in_chain(items, index, done), pure=False,
                               key=f"seacam-item-{index}-{time.monotonic_ns()}")
        pending[future] = (index, lane)
        queue.add(future)

    queue = as_completed()
    try:
        for lane in list(lanes):
            submit(lane)
        for future in queue:
            index, lane = pending.pop(future)
            finish(index, future.result())
            advance()
            if lanes[lane]:
                submit(lane)
    finally:
        for future in list(pending):
            future.cancel()
