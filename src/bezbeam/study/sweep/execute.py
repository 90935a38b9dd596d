"""Running a sweep: each case a Dask task (:func:`run_case`) on an embedded
``LocalCluster`` or an existing scheduler, cases already finished with the same
parameters skipped, failing cases recorded. Dask is imported inside the functions
that use it."""

from __future__ import annotations

import json
import os
import shutil
import sys
import time
import uuid
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ...errors import InputError
from ...io.results import write_json
from ...io.scenario import Scenario
from ...viz.progress import Progress
from .results import collect_outputs, write_results
from .spec import Case, Sweep, output_columns, renamed


def run_case(task: dict[str, Any]) -> dict[str, Any]:
    """Run one case into its folder and collect its outputs: the Dask task.

    ``task``: ``case``, ``folder`` (absolute), ``scenario``, ``parameters``,
    ``fingerprint``, ``label`` (the case's name in errors), ``outputs``, ``sensor``,
    ``time``. Never raises for a failing case: any error becomes ``status = "failed"``
    with its message.
    """
    from ..run import run

    folder = Path(task["folder"])
    status, message = "failed", ""
    outputs: dict[str, Any] = dict.fromkeys(output_columns(task["outputs"]))
    try:
        _new_case_folder(folder, {key: task[key] for key in ("case", "parameters", "fingerprint")})
        scenario: Scenario = task["scenario"]
        try:
            result = run(scenario, folder, quiet=True, render=False)
            status, message = result.status, result.message
        except InputError as exc:
            raise renamed(exc, str(scenario.path), task["label"]) from None
        outputs = collect_outputs(folder, task["outputs"], task["sensor"], task["time"])
    except Exception as exc:  # a case must not stop the sweep
        status = "failed"
        message = str(exc) if isinstance(exc, InputError) else f"{type(exc).__name__}: {exc}"
    return {
        "case": task["case"],
        "status": status,
        "message": _one_line(message),
        "outputs": outputs,
        "pid": os.getpid(),
    }


def _new_case_folder(folder: Path, info: dict[str, Any]) -> None:
    """An empty case folder with its ``case.json`` (``info``): nothing of an earlier
    run is left to be mistaken for this one's."""
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    write_json(folder / "case.json", info)


def _one_line(message: object) -> str:
    return " ".join(str(message).split())


def _finished(case: Case, folder: Path) -> bool:
    """Whether an earlier run of this case (same parameters, same scenario) went ok."""
    try:
        summary = json.loads((folder / "summary.json").read_text())
        info = json.loads((folder / "case.json").read_text())
    except (OSError, ValueError):
        return False
    return (
        summary.get("status") == "ok"
        and info.get("parameters") == json.loads(json.dumps(case.parameters, default=str))
        and info.get("fingerprint") == case.fingerprint
    )


@dataclass
class SweepReport:
    """What a sweep did: one record per case (``case``, ``name``, ``parameters``,
    ``status``, ``message``, ``outputs``, ``resumed``), the ids run and skipped."""

    out: Path
    records: list[dict[str, Any]]
    ran: list[str]
    skipped: list[str]
    wall_time_s: float
    scheduler: str

    @property
    def failed(self) -> list[str]:
        return [r["case"] for r in self.records if r["status"] != "ok"]

    def record(self, case_id: str) -> dict[str, Any]:
        return next(r for r in self.records if r["case"] == case_id)


@contextmanager
def _client(scheduler: str | None, workers: int) -> Iterator[Any]:
    """A dask.distributed client: of the scheduler at ``scheduler``, or of an embedded
    LocalCluster of ``workers`` single-threaded worker processes on 127.0.0.1."""
    import logging

    from dask.distributed import Client, LocalCluster

    if scheduler:
        try:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError("", "--scheduler", f"cannot connect to {scheduler}: {exc}") from None
        with client:
            yield client
        return
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
            scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},  # its HTTP server: any free port
            silence_logs=logging.ERROR,
        ) as cluster,
        Client(cluster, set_as_default=False) as client,
    ):
        yield client


def run_sweep(
    sweep: Sweep,
    out: str | os.PathLike[str],
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    quiet: bool = True,
) -> SweepReport:
    """Run every case of ``sweep`` not already finished in ``out`` and gather the results.

    Each case is a Dask task (:func:`run_case`) writing ``OUT/cases/<id>``. With
    ``scheduler`` (an address such as ``tcp://127.0.0.1:8786``) the tasks go to that
    cluster, whose workers must see ``OUT`` at the same path; otherwise to an embedded
    ``LocalCluster`` of ``workers`` processes (default: the number of cores, at most
    the number of cases to run). ``sweep.csv`` / ``sweep.json`` are rewritten as cases
    finish.
    """
    started = time.perf_counter()
    out = Path(out).resolve()
    if out.exists() and not out.is_dir():
        raise InputError(str(out), "", "output path exists and is not a folder")
    if workers is not None and workers < 1:
        raise InputError("", "--workers", f"must be at least 1, got {workers}")
    cases_dir = out / "cases"
    records: dict[str, dict[str, Any]] = {}
    todo: list[Case] = []
    skipped: list[str] = []
    for case in sweep.cases:  # read only: nothing is written before the cluster answers
        folder = cases_dir / case.id
        record = {
            "case": case.id,
            "name": case.name,
            "parameters": case.parameters,
            "status": "pending",
            "message": "",
            "outputs": dict.fromkeys(sweep.columns),
            "resumed": False,
        }
        records[case.id] = record
        if case.scenario is None:
            record.update(status="failed", message=case.error)
        elif _finished(case, folder):
            try:
                record["outputs"] = collect_outputs(folder, sweep.outputs, sweep.sensor, sweep.time)
            except (OSError, ValueError, IndexError, KeyError):
                todo.append(case)
                continue
            record.update(status="ok", resumed=True)
            skipped.append(case.id)
        else:
            todo.append(case)
    ordered = [records[c.id] for c in sweep.cases]
    if todo and not quiet:
        _announce(todo, min(workers or os.cpu_count() or 1, len(todo)))
    address = scheduler or ""
    bar = Progress(len(sweep.cases), quiet, delay=0.0)

    def write(**extra: Any) -> None:
        write_results(sweep, out, ordered, {"scheduler": address, **extra})

    def progress() -> None:
        done = sum(r["status"] != "pending" for r in ordered)
        failed = sum(r["status"] not in ("ok", "pending") for r in ordered)
        notes = (f", {len(skipped)} resumed" if skipped else "") + (f", {failed} failed" if failed else "")
        bar.update(done, f"{done}/{len(sweep.cases)} cases{notes}")

    with ExitStack() as stack:
        client = None
        if todo:  # connect (or start the cluster) first: a bad --scheduler writes nothing
            n = workers or os.cpu_count() or 1
            client = stack.enter_context(_client(scheduler, min(n, len(todo))))
            address = client.scheduler.address if scheduler is None else scheduler
        out.mkdir(parents=True, exist_ok=True)
        for case in sweep.cases:
            if case.scenario is None:  # the folder says why the case did not run
                info = {"case": case.id, "parameters": case.parameters, "fingerprint": case.fingerprint}
                _new_case_folder(cases_dir / case.id, {**info, "error": case.error})
        write()
        progress()
        try:
            if client is not None:
                last_write = 0.0
                for case_id, result in _submit(client, sweep, todo, cases_dir):
                    record = records[case_id]
                    record["status"] = result["status"]
                    record["message"] = _one_line(result["message"])
                    record["outputs"] = {c: result["outputs"].get(c) for c in sweep.columns}
                    if time.perf_counter() - last_write > 0.5:  # at most twice a second
                        write()
                        last_write = time.perf_counter()
                    progress()
        finally:
            bar.close()
            write(wall_time_s=time.perf_counter() - started)
    return SweepReport(out, ordered, [c.id for c in todo], skipped, time.perf_counter() - started, address)


def _announce(todo: list[Case], workers: int) -> None:
    """One line on stderr before a long sweep (:func:`bezbeam.study.estimate.sweep_announcement`)."""
    from ..estimate import sweep_announcement

    line = sweep_announcement([c.scenario for c in todo], workers)
    if line is not None:
        print(line, file=sys.stderr, flush=True)


def _submit(client: Any, sweep: Sweep, todo: list[Case], cases_dir: Path) -> Iterator[tuple[str, dict]]:
    """Submit one task per case to ``client``; yield ``(case id, result)`` as they finish."""
    from dask.distributed import as_completed

    token = uuid.uuid4().hex[:8]
    cases: dict[str, str] = {}  # task key -> case id
    futures = []
    for case in todo:
        task = {
            "case": case.id,
            "folder": str(cases_dir / case.id),
            "scenario": case.scenario,
            "parameters": case.parameters,
            "fingerprint": case.fingerprint,
            "label": f"{sweep.file} case {case.id}",
            "outputs": sweep.outputs,
            "sensor": sweep.sensor,
            "time": sweep.time,
        }
        future = client.submit(run_case, task, key=f"bezbeam-case-{case.id}-{token}", pure=False)
        cases[future.key] = case.id
        futures.append(future)
    for future in as_completed(futures, loop=client.loop):
        try:
            result = future.result()
        except Exception as exc:  # the worker died, or the task could not run at all
            result = {"status": "failed", "message": f"{type(exc).__name__}: {exc}", "outputs": {}}
        yield cases[future.key], result
