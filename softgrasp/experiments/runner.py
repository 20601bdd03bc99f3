"""A resumable, parallel runner of seeded trials that writes one CSV row per finished trial.

Every trial is a ``TrialSpec``; a trial function maps it to a ``trial.record.TrialRecord``.
Rows are written as soon as a trial ends (the whole file is rewritten to a temporary file and
renamed over the old one, so a kill never leaves half a row), kept sorted by (experiment, config,
trial) so serial, parallel and Dask runs write the same file. Every row records the provenance of
the code that ran it (``provenance.provenance()``, version and fingerprint): a rerun skips the trials
whose rows are of this code and reruns the stale ones, replacing their rows. Trials run in this
process, in local worker processes, or on a Dask cluster (an existing scheduler, or a local cluster
started for the run); a trial's outcome depends only on its spec.
An experiment may add columns of its own (``TrialSpec.extra``, ``ResultsFile(columns=...)``),
e.g. the noise level of a sweep; they stand after ``seed``.

Given a branched trial function, a trial with in-hand localization (HI, SI) and the same trial of
its hand without it (H, S) run as one unit: the grasp they share is simulated once and the trial
without in-hand localization goes on in a forked copy (``trial.run.run_trial_branched``), each
row the same as when run alone.
"""

from __future__ import annotations

import csv
import io
import math
import multiprocessing as mp
import os
import tempfile
import time
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as done_first
from dataclasses import dataclass
from pathlib import Path

from tqdm.auto import tqdm

from ..configs import check_config
from ..errors import InputError
from ..trial.record import TrialRecord
from .provenance import provenance


class ResultsError(InputError):
    """A results file or a run request that cannot be used as it is."""


@dataclass(frozen=True)
class TrialSpec:
    """One seeded trial. ``noise`` is the planar pose noise (x mm, y mm, theta deg) or None;
    ``extra`` holds the experiment's own columns as (name, number) pairs, written into its row."""

    experiment: str
    config: str
    trial: int
    seed: int
    noise: tuple[float, float, float] | None = None
    extra: tuple[tuple[str, float], ...] = ()

    @property
    def key(self) -> tuple[str, str, int]:
        return (self.experiment, self.config, self.trial)


#: Columns of a results file, in order; ``time_ms`` is the only one that varies between runs, and
#: ``version`` holds the provenance (``VERSION+FINGERPRINT``) of the code that ran the row.
COLUMNS = (
    "experiment",
    "config",
    "trial",
    "seed",
    "noise_x_mm",
    "noise_y_mm",
    "noise_theta_deg",
    "outcome",
    "grasped",
    "assembled",
    "inhand_before_mm",
    "inhand_before_deg",
    "inhand_after_mm",
    "inhand_after_deg",
    "finger_mask_iou",
    "carry_drift_mm",
    "carry_drift_deg",
    "contact_yield_mm",
    "contact_yield_deg",
    "lower_moved_mm",
    "time_ms",
    "version",
)
_INT = {"trial", "seed", "grasped", "assembled"}
_STR = {"experiment", "config", "outcome", "version"}


def columns_with(extra: Iterable[str] = ()) -> tuple[str, ...]:
    """The columns of a results file with an experiment's ``extra`` columns (numbers), after ``seed``."""
    extra = tuple(extra)
    clash = [c for c in extra if c in COLUMNS]
    if clash or len(set(extra)) != len(extra):
        raise ResultsError(f"extra columns {list(extra)} repeat a column ({clash or 'each other'})")
    i = COLUMNS.index("seed") + 1
    return COLUMNS[:i] + extra + COLUMNS[i:]


def row_from_result(
    spec: TrialSpec, record: TrialRecord, time_ms: float, version: str | None = None
) -> dict:
    """A results row: the spec's columns, the record's (``TrialRecord.csv_fields``), the time and
    the provenance ``version`` (default this checkout's, ``provenance()``)."""
    nx, ny, nt = spec.noise if spec.noise is not None else (0.0, 0.0, 0.0)
    return {
        "experiment": spec.experiment,
        "config": spec.config,
        "trial": spec.trial,
        "seed": spec.seed,
        "noise_x_mm": float(nx),
        "noise_y_mm": float(ny),
        "noise_theta_deg": float(nt),
        **record.csv_fields(),
        "time_ms": float(time_ms),
        "version": provenance() if version is None else version,
        **{k: float(v) for k, v in spec.extra},
    }


def _parse(row: dict[str, str], columns: tuple[str, ...], where: str) -> dict:
    out = {}
    for col in columns:
        text = row[col]
        try:
            out[col] = text if col in _STR else int(text) if col in _INT else float(text)
        except ValueError:
            raise ResultsError(f"{where}: column {col!r} holds {text!r}, not a number") from None
    return out


def _key(row: dict) -> tuple[str, str, int]:
    return (row["experiment"], row["config"], row["trial"])


def _format(value) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else repr(value)
    return str(value)


class ResultsFile:
    """The rows of one CSV results file; ``add`` writes the file atomically. ``extra`` names the
    experiment's own columns (see ``columns_with``), ``measured`` those its trials' records add; a
    file with other columns is refused.
    ``rows`` holds every stored row; those whose ``version`` is not ``current`` (default: this
    checkout's ``provenance()``) are stale: ``done`` leaves them out, so they run again, and
    ``add`` replaces them."""

    def __init__(
        self,
        path: str | Path,
        extra: Iterable[str] = (),
        current: str | None = None,
        measured: Iterable[str] = (),
    ):
        self.path = Path(path)
        self.extra = tuple(extra)
        self.measured = tuple(measured)  # numbers the trial's record adds (its ``csv_fields``)
        self.columns = columns_with(self.extra + self.measured)
        self.current = provenance() if current is None else current
        self.rows: list[dict] = self._load()

    def _load(self) -> list[dict]:
        if not self.path.exists():
            return []
        with open(self.path, newline="") as f:
            reader = csv.DictReader(f)
            if tuple(reader.fieldnames or ()) != self.columns:
                raise ResultsError(
                    f"{self.path}: its columns {reader.fieldnames} are not this softgrasp's "
                    f"{list(self.columns)}; move it away to start afresh"
                )
            rows = []
            for line, row in enumerate(reader, start=2):
                where = f"{self.path}, line {line}"
                if None in row or any(v is None for v in row.values()):
                    raise ResultsError(f"{where}: malformed row (wrong number of fields)")
                rows.append(_parse(row, self.columns, where))
        keys = [_key(r) for r in rows]
        if len(set(keys)) != len(keys):
            raise ResultsError(f"{self.path}: the same trial appears twice")
        return rows

    def done(self) -> set[tuple[str, str, int]]:
        """The keys (experiment, config, trial) of the rows of this code (not stale)."""
        return {_key(r) for r in self.rows if r["version"] == self.current}

    def stale(self) -> set[tuple[str, str, int]]:
        """The keys of the rows of other code (another version or fingerprint)."""
        return {_key(r) for r in self.rows if r["version"] != self.current}

    def add(self, row: dict) -> None:
        """Store ``row``, replacing a stored row of the same trial, and rewrite the file."""
        self.rows = [r for r in self.rows if _key(r) != _key(row)]
        self.rows.append(row)
        self.rows.sort(key=lambda r: (r["experiment"], r["config"], r["trial"]))
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.columns)
        for r in self.rows:
            writer.writerow([_format(r[c]) for c in self.columns])
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.name}.")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(buf.getvalue())
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, 0o644)
            os.replace(tmp, self.path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise


def _timed(
    trial_fn: Callable[[TrialSpec], TrialRecord], spec: TrialSpec
) -> tuple[TrialSpec, TrialRecord, float]:
    t0 = time.perf_counter()
    result = trial_fn(spec)
    return spec, result, (time.perf_counter() - t0) * 1e3


def _timed_unit(trial_fn, branched_fn, unit: tuple[TrialSpec, ...]) -> list[tuple]:
    """(spec, record, ms) of every trial of a work unit (``branch_units``): alone through
    ``trial_fn``, or a pair through ``branched_fn(spec with IOL, spec without)``, each trial's time
    its record's total (the shared grasp and its own stages)."""
    if len(unit) == 1:
        return [_timed(trial_fn, unit[0])]
    records = branched_fn(*unit)
    return [(s, r, float(r.timings_ms["total"])) for s, r in zip(unit, records)]


def branch_units(specs: list[TrialSpec]) -> list[tuple[TrialSpec, ...]]:
    """The specs as work units, in order of their first spec: a spec with in-hand localization
    (HI, SI) and the one of its hand without it (H, S) of the same experiment, trial, seed, noise and
    extra columns as a pair (that one first); every other spec alone."""

    def key(s: TrialSpec):
        return (s.experiment, s.trial, s.seed, s.noise, s.extra, check_config(s.config)[0])

    groups: dict = {}
    for s in specs:
        groups.setdefault(key(s), []).append(s)
    units = []
    for s in specs:
        group = groups.get(key(s))
        if group is None:
            continue  # already placed with its partner
        del groups[key(s)]
        with_iol = [g for g in group if check_config(g.config)[1]]
        without = [g for g in group if not check_config(g.config)[1]]
        if len(with_iol) == 1 and len(without) == 1:
            units.append((with_iol[0], without[0]))
        else:
            units.extend((g,) for g in group)
    return units


#: ``scheduler`` value that starts a Dask LocalCluster of ``workers`` processes for the run.
LOCAL_CLUSTER = "local"


def _connect_scheduler(address: str, workers: int):
    """A Dask client of the scheduler at ``address``, or of a LocalCluster of ``workers``
    single-threaded processes when ``address`` is ``LOCAL_CLUSTER``; with the cluster to close."""
    try:  # optional: only a Dask run needs it
        from distributed import Client, LocalCluster
    except ImportError:
        raise ResultsError("--scheduler needs dask.distributed (pip install distributed)") from None
    if address == LOCAL_CLUSTER:
        cluster = LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        )
        return Client(cluster), cluster
    try:
        return Client(address, timeout="10s"), None
    except (OSError, TimeoutError) as e:
        raise ResultsError(
            f"the Dask scheduler at {address} does not answer ({e.__class__.__name__})"
        ) from None


def _unit_cost(unit: tuple[TrialSpec, ...]) -> tuple:
    """A sort key, largest first, of a work unit's expected run time: pairs before single trials,
    the soft hand's (about 3x the jaws' steps' cost) before the jaws', complete before noise."""
    hand = check_config(unit[0].config)[0]
    return (len(unit), hand == "soft", unit[0].experiment == "complete")


def _stale(spec: TrialSpec, row: dict) -> str | None:
    """How a stored row differs from the spec of the same trial (seed, noise, extra columns), or None."""
    nx, ny, nt = spec.noise if spec.noise is not None else (0.0, 0.0, 0.0)
    want = {
        "seed": spec.seed,
        "noise_x_mm": float(nx),
        "noise_y_mm": float(ny),
        "noise_theta_deg": float(nt),
        **{k: float(v) for k, v in spec.extra},
    }
    diff = [f"{k} {row[k]!r} (now {v!r})" for k, v in want.items() if row[k] != v]
    return ", ".join(diff) if diff else None


def run_trials(
    specs: Iterable[TrialSpec],
    trial_fn: Callable[[TrialSpec], TrialRecord],
    results: ResultsFile,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    branched_fn: Callable[[TrialSpec, TrialSpec], tuple[TrialRecord, TrialRecord]] | None = None,
) -> list[dict]:
    """Run the trials of ``specs`` not yet in ``results``, writing each row as it finishes.

    ``trial_fn`` must be a module-level function (it is pickled to the workers). Serial when
    ``workers`` is 1 and no ``scheduler`` is given; else ``workers`` local processes, or the Dask
    cluster at ``scheduler`` (``LOCAL_CLUSTER``: a local one of ``workers`` processes). Parallel
    runs start the longest work units first (``_unit_cost``), so that no worker waits at the end.
    ``branched_fn`` (module level too), if given, runs the pairs of ``branch_units`` from one
    grasp: (spec with in-hand localization, spec without) to their two records.
    Returns the rows added. A trial that raises stops the run after the rows already written.
    Stale rows (of other code, ``ResultsFile.stale``) rerun and are replaced. A stored row of this
    code whose seed, noise or extra columns differ from its spec's (the experiment's settings changed
    since it ran) is refused before anything runs, the file untouched.
    """
    if workers < 1:
        raise ResultsError(f"--workers must be at least 1, got {workers}")
    specs = list(specs)
    for s in specs:
        if {k for k, _ in s.extra} != set(results.extra):
            raise ResultsError(
                f"trial {s.key} carries the columns {[k for k, _ in s.extra]}, "
                f"{results.path} has {list(results.extra)}"
            )
    done = results.done()
    stored = {_key(r): r for r in results.rows if _key(r) in done}
    for s in specs:
        why = _stale(s, stored[s.key]) if s.key in stored else None
        if why:
            raise ResultsError(
                f"{results.path}: trial {s.key} was run with other settings ({why}); "
                f"move the file away to rerun"
            )
    todo = [s for s in specs if s.key not in done]
    if len({s.key for s in todo}) != len(todo):
        raise ResultsError("the same trial is requested twice")
    added: list[dict] = []
    bar = tqdm(total=len(todo), disable=not progress or not todo, unit="trial", smoothing=0.1)
    units = branch_units(todo) if branched_fn is not None else [(s,) for s in todo]
    if scheduler is not None or workers > 1:
        units.sort(key=_unit_cost, reverse=True)  # stable: equal costs keep their order

    def record(done_unit):
        for spec, result, ms in done_unit:
            row = row_from_result(spec, result, ms, results.current)
            results.add(row)
            added.append(row)
            bar.update(1)

    try:
        if scheduler is not None:
            from distributed import as_completed  # optional: only a Dask run needs it

            client, cluster = _connect_scheduler(scheduler, workers)
            try:
                futures = [
                    client.submit(_timed_unit, trial_fn, branched_fn, u, pure=False) for u in units
                ]
                for fut in as_completed(futures):
                    record(fut.result())
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
        elif workers == 1 or len(units) <= 1:
            for u in units:
                record(_timed_unit(trial_fn, branched_fn, u))
        else:
            with ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as pool:
                futures = [pool.submit(_timed_unit, trial_fn, branched_fn, u) for u in units]
                try:
                    for fut in done_first(futures):
                        record(fut.result())
                except BaseException:
                    for fut in futures:
                        fut.cancel()
                    raise
    finally:
        bar.close()
    return added
