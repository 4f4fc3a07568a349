"""Running trial specs: each trial in its own forked worker process (or as a Ray task), each
record written as it finishes, trials with a record skipped.

Each trial runs in its own forked worker process, at most ``jobs`` at a time (default: all
cores), with a tqdm progress bar. A trial that raises, or whose worker process dies (a
segfault, an out-of-memory kill), becomes a recorded failure (``"crashed": true``) and the
experiment carries on; a physics blow-up is already a recorded failure of the trial itself. A
record is reused when it exists and was made from the same spec; a run that was interrupted,
started again, does only the missing trials. With ``executor="ray"`` the same specs run as Ray
tasks (``ray.init(address=...)``) and the records land in the same place (the driver writes
them).
"""

from __future__ import annotations

import functools
import logging
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from youbotsim.errors import ConfigError
from youbotsim.experiments.handoff import run_handoff_spec
from youbotsim.experiments.provenance import code_version
from youbotsim.experiments.records import (
    crash_record,
    died,
    json_roundtrip,
    read_record,
    record_matches,
    record_path,
    write_json_atomic,
)
from youbotsim.experiments.specs import TrialSpec

log = logging.getLogger(__name__)

TrialFn = Callable[[TrialSpec], Mapping[str, Any]]


#: the key under which a trial function returns its state log (the ``.npz`` file's bytes);
#: :func:`run_trials` writes it beside the record and leaves it out of the record
STATES_KEY = "_states_npz"


def states_path(records_dir: str | os.PathLike[str], spec: TrialSpec) -> Path:
    """``records_dir/<experiment>/<trial>.states.npz``: the trial's state log."""
    return record_path(records_dir, spec).with_suffix(".states.npz")


def _write_states(records_dir: str | os.PathLike[str], spec: TrialSpec, rec: dict[str, Any]) -> None:
    """Take the state log out of ``rec`` (if it has one) and write it beside the record; without
    one, remove an earlier run's log there (it would show another trial than the record)."""
    blob = rec.pop(STATES_KEY, None)
    if blob is not None:
        from youbotsim.trial.statelog import write_bytes_atomic

        write_bytes_atomic(states_path(records_dir, spec), blob)
    else:
        states_path(records_dir, spec).unlink(missing_ok=True)


def run_spec(spec: TrialSpec, states: bool = False) -> dict[str, Any]:
    """Run one spec on the physics and return its record (the default trial function); with
    ``states``, its state log under :data:`STATES_KEY`."""
    if spec.kind == "handoff":
        return run_handoff_spec(spec)
    if states:
        from youbotsim.trial.loop import Trial

        trial = Trial(spec.trial_config(), log_states=True)
        rec = trial.run().to_dict()
        assert trial.state_log is not None
        rec[STATES_KEY] = trial.state_log.to_bytes()
        return rec
    from youbotsim.trial.runner import run_trial

    return dict(run_trial(spec.trial_config(), None))


#: the genuine default trial function (see :func:`run_trials`)
_RUN_SPEC = run_spec


def _default_fn(states: bool) -> TrialFn:
    """:func:`run_spec`, keeping the state log with ``states`` (a ``run_spec`` replaced by a
    stand-in, as the tests do, is called as it is: without a log)."""
    return functools.partial(run_spec, states=True) if states and run_spec is _RUN_SPEC else run_spec


def _execute(spec: TrialSpec, trial_fn: TrialFn) -> dict[str, Any]:
    """Run ``trial_fn(spec)``; an exception becomes a crash record. Adds ``spec``."""
    from youbotsim.trial.record import to_jsonable

    t0 = time.perf_counter()
    blob = None
    try:
        raw = dict(trial_fn(spec))
        blob = raw.pop(STATES_KEY, None)
        rec = to_jsonable(raw)
    except Exception as exc:  # noqa: BLE001 - a crash of one trial must not end the experiment
        rec = crash_record(spec, f"{type(exc).__name__}: {exc}", traceback.format_exc(), time.perf_counter() - t0)
    rec["spec"] = json_roundtrip(spec.to_dict())
    if blob is not None:
        rec[STATES_KEY] = blob
    return rec


def _child(spec: TrialSpec, trial_fn: TrialFn, conn: Any) -> None:
    """Worker process body: run one trial, send its record, exit."""
    try:
        rec = _execute(spec, trial_fn)
        conn.send(rec)
    except KeyboardInterrupt:
        pass
    finally:
        conn.close()


@dataclass
class RunSummary:
    """What :func:`run_trials` did.

    Attributes:
        ran: trial ids run now; skipped: trial ids whose record was reused;
        crashed: trial ids that crashed; failed: trial ids that ended as failures (crashes too);
        wall_time: wall-clock time of the run [s].
    """

    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    crashed: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    wall_time: float = 0.0


def default_jobs() -> int:
    """All cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def run_trials(
    specs: Sequence[TrialSpec],
    records_dir: str | os.PathLike[str],
    *,
    jobs: int | None = None,
    trial_fn: TrialFn | None = None,
    executor: str = "local",
    ray_address: str | None = None,
    progress: bool = True,
    desc: str = "trials",
    force: bool = False,
    states: bool = True,
) -> RunSummary:
    """Run the specs that have no record yet; write each record as it finishes.

    Args:
        specs: the trials (ids must be unique per experiment).
        records_dir: records go to ``records_dir/<experiment>/<trial>.json``.
        jobs: worker processes (default: all cores); ignored by Ray.
        trial_fn: spec -> record (default :func:`run_spec`, the physics); must be picklable
            (a module-level function).
        executor: ``local`` (a pool of forked processes) or ``ray``.
        ray_address: passed to ``ray.init(address=...)`` (None: start a local Ray).
        progress: show a tqdm progress bar (on stderr).
        desc: the bar's label.
        force: run every spec again, even those with a record.
        states: keep each physics trial's state log beside its record
            (``<trial>.states.npz``, :func:`states_path`; ``youbotsim video`` renders it), when
            ``trial_fn`` is the default.

    Raises:
        ConfigError: bad arguments, duplicate trial ids, Ray not installed.
    """
    t0 = time.perf_counter()
    fn = trial_fn or _default_fn(states)
    if jobs is not None and (not isinstance(jobs, int) or jobs < 1):
        raise ConfigError("--jobs", None, f"must be an integer >= 1, got {jobs!r}")
    if executor not in ("local", "ray"):
        raise ConfigError("--executor", None, f"must be local or ray, got {executor!r}")
    ids = [(s.experiment, s.trial) for s in specs]
    if len(set(ids)) != len(ids):
        dup = next(i for i in ids if ids.count(i) > 1)
        raise ConfigError("experiment", dup[0], f"trial id {dup[1]!r} appears twice")
    summary = RunSummary()
    todo: list[TrialSpec] = []
    reused: list[dict[str, Any]] = []  # the records kept
    replaced: list[TrialSpec] = []  # specs whose record, made from other settings, is run again
    interrupted: list[TrialSpec] = []  # specs whose worker died last time (never reused)
    digests: dict[str, str | None] = {}
    for s in specs:
        rec = None if force else read_record(record_path(records_dir, s))
        if record_matches(rec, s, digests):
            summary.skipped.append(f"{s.experiment}/{s.trial}")
            reused.append(rec)  # type: ignore[arg-type]
        else:
            todo.append(s)
            if rec is not None and died(rec) and rec.get("spec") == json_roundtrip(s.to_dict()):
                interrupted.append(s)
            elif rec is not None:
                replaced.append(s)
    if reused:
        _warn_other_code(reused)
        raised = [r for r in reused if r.get("crashed")]
        if raised:
            log.warning("%d of the records reused are of trials that crashed (e.g. %s/%s: %s): "
                        "--force runs them again", len(raised), raised[0]["spec"]["experiment"],
                        raised[0]["spec"]["trial"], str(raised[0].get("failure"))[:120])
    if interrupted:
        log.warning("%d trial(s) in %s whose worker died when last run are run again (e.g. %s/%s)",
                    len(interrupted), records_dir, interrupted[0].experiment, interrupted[0].trial)
    if replaced:
        log.warning("%d record(s) in %s were made from other settings (or another blueprint) and are run "
                    "again, replacing them (e.g. %s/%s): use another folder to keep both",
                    len(replaced), records_dir, replaced[0].experiment, replaced[0].trial)
    if todo:
        from tqdm import tqdm

        from youbotsim.outputs import bar_width

        tqdm.monitor_interval = 0  # no monitor thread: the workers are forked
        bar = tqdm(total=len(todo), desc=desc, unit="trial", disable=not progress, **bar_width())
        try:
            provenance = code_version()

            def done(spec: TrialSpec, rec: dict[str, Any]) -> None:
                _write_states(records_dir, spec, rec)  # before the record: a record means its log is there
                # the worker's own MuJoCo version (a Ray worker may run another one) over the parent's
                rec["provenance"] = {**provenance, **(rec.pop("provenance", None) or {})}  # last key, as before
                write_json_atomic(record_path(records_dir, spec), rec)
                tid = f"{spec.experiment}/{spec.trial}"
                summary.ran.append(tid)
                if rec.get("crashed"):
                    summary.crashed.append(tid)
                    log.warning("trial %s crashed: %s", tid, rec.get("failure"))
                if not rec.get("success"):
                    summary.failed.append(tid)
                bar.update(1)
                bar.set_postfix_str(f"failed {len(summary.failed)}")

            if executor == "ray":
                _run_ray(todo, fn, done, ray_address)
            else:
                _run_local(todo, fn, done, jobs or default_jobs())
        finally:
            bar.close()
    summary.wall_time = time.perf_counter() - t0
    return summary


def _precheck(todo: Sequence[TrialSpec]) -> None:
    """The blueprint checks of the physics trials (:func:`~youbotsim.trial.deploy.checked`),
    made here once for each blueprint, robots and assembly parameters that more than one
    trial shares: the workers forked after inherit the outcomes instead of each making them
    (0.3-0.7 s of a trial's start for the shipped blueprints). One trial's own checks are left
    to it (they run in parallel there). A failed check is left for the trial to report, as
    without this."""
    from youbotsim.trial.deploy import check_key, checked
    from youbotsim.trial.loop import deploy_arguments

    shared: dict[tuple[Any, ...], list[Any]] = {}
    for spec in todo:
        if spec.kind == "handoff":
            continue
        try:
            args = deploy_arguments(spec.trial_config())
        except Exception:  # noqa: BLE001 - the trial itself meets it again and records it
            continue
        shared.setdefault(check_key(*args), [args, 0])[1] += 1
    for args, n in shared.values():
        if n > 1:
            try:
                checked(*args)
            except Exception:  # noqa: BLE001 - as above
                continue


def _warn_other_code(reused: Sequence[Mapping[str, Any]]) -> None:
    """Say (one warning) how many of the ``reused`` records another commit of the code made,
    or the same commit with(out) local changes: records are keyed by spec, not by code."""
    now = code_version()
    other: dict[tuple[Any, Any], int] = {}
    for rec in reused:
        made = rec.get("provenance") or {}
        key = (made.get("commit"), made.get("modified"))
        if now.get("commit") is not None and key != (now.get("commit"), now.get("modified")):
            other[key] = other.get(key, 0) + 1
    if other:
        def name(key: tuple[Any, Any]) -> str:
            return f"{key[0] or 'unknown code'}{' + changes' if key[1] else ''}"

        made_by = ", ".join(f"{n} by {name(k)}" for k, n in sorted(other.items(), key=lambda kv: str(kv[0])))
        log.warning("%d of the %d records reused were made by other code (%s; this is %s): "
                    "--force runs them again", sum(other.values()), len(reused), made_by,
                    name((now.get("commit"), now.get("modified"))))


def _run_local(todo: Sequence[TrialSpec], fn: TrialFn, done: Callable[[TrialSpec, dict[str, Any]], None],
               jobs: int) -> None:
    """One forked process per trial, at most ``jobs`` at once."""
    if getattr(fn, "func", fn) is _RUN_SPEC:
        _precheck(todo)
    from multiprocessing.connection import wait

    ctx = mp.get_context("fork")
    # the largest teams first (longest trials): a shorter tail when the pool drains
    pending = deque(sorted(todo, key=lambda s: -(s.n_assembly + s.n_delivery)))
    running: dict[Any, tuple[Any, TrialSpec, float]] = {}
    # SIGTERM (a scheduler's or a user's kill) ends the run like Ctrl-C: the workers are
    # stopped below, none is left orphaned (the default action would kill this process at
    # once, past the cleanup); a worker inherits the handler and stops without a record
    prev = signal.signal(signal.SIGTERM, _interrupt) if threading.current_thread() is threading.main_thread() else None
    try:
        while pending or running:
            while pending and len(running) < jobs:
                spec = pending.popleft()
                r, w = ctx.Pipe(duplex=False)
                proc = ctx.Process(target=_child, args=(spec, fn, w), name=f"trial {spec.trial}", daemon=True)
                proc.start()
                w.close()
                running[r] = (proc, spec, time.perf_counter())
            for conn in wait(list(running)):
                proc, spec, t_start = running.pop(conn)
                try:
                    rec = conn.recv()
                except (EOFError, OSError):
                    rec = None
                conn.close()
                proc.join()
                if rec is None:
                    code = proc.exitcode
                    if code in (0, -signal.SIGINT, -signal.SIGTERM):
                        # interrupted (Ctrl-C reaches the workers too): no record, so a rerun does it
                        log.warning("trial %s/%s was interrupted; not recorded", spec.experiment, spec.trial)
                        continue
                    how = f"signal {-code}" if code is not None and code < 0 else f"exit code {code}"
                    rec = crash_record(spec, f"the worker process died ({how})", None, time.perf_counter() - t_start)
                    rec["spec"] = json_roundtrip(spec.to_dict())
                done(spec, rec)
    finally:
        for conn, (proc, _, _) in running.items():
            if proc.is_alive():
                proc.terminate()
            proc.join(timeout=5)
            if proc.is_alive():
                proc.kill()
                proc.join(timeout=5)
            conn.close()
        if prev is not None:
            signal.signal(signal.SIGTERM, prev)


def _interrupt(signum: int, frame: Any) -> None:  # noqa: ARG001 - a signal handler's signature
    """SIGTERM as Ctrl-C (:func:`_run_local`)."""
    raise KeyboardInterrupt


def _ray_task(spec_dict: dict[str, Any], fn: TrialFn) -> dict[str, Any]:
    """A Ray task: one trial (exceptions become crash records, as in a local worker)."""
    return _execute(TrialSpec.from_dict(spec_dict), fn)


def _run_ray(todo: Sequence[TrialSpec], fn: TrialFn, done: Callable[[TrialSpec, dict[str, Any]], None],
             address: str | None) -> None:
    """The specs as Ray tasks; the driver writes the records as the tasks finish.

    Workers must see the same repository path (blueprints are resolved from it).
    """
    try:
        import ray
    except ImportError:
        raise ConfigError("--executor", "ray", "Ray is not installed (pip install 'ray[default]')") from None
    if not ray.is_initialized():
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    task = ray.remote(num_cpus=1)(_ray_task)
    futures = {task.remote(s.to_dict(), fn): s for s in todo}
    while futures:
        ready, _ = ray.wait(list(futures), num_returns=1)
        for ref in ready:
            spec = futures.pop(ref)
            try:
                rec = ray.get(ref)
            except Exception as exc:  # noqa: BLE001 - a lost worker is a crash of that trial
                rec = crash_record(spec, f"Ray task failed: {type(exc).__name__}: {exc}")
                rec["spec"] = json_roundtrip(spec.to_dict())
            done(spec, rec)


__all__ = ["RunSummary", "STATES_KEY", "TrialFn", "default_jobs", "run_spec", "run_trials", "states_path"]
