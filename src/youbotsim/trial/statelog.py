"""A trial's state log: what it takes to redraw the scene at a fixed rate of simulated time.

:class:`StateLogger` is fed by :class:`~youbotsim.trial.loop.Trial` after every control period
(one call, :meth:`StateLogger.append`); it keeps a sample at the first control period at or
after each ``k / rate`` simulated seconds (20 Hz by default) and only reads the world and the
executor, so a trial's record is the same with and without the log. A sample holds:

- ``qpos`` of the whole scene (float32: sub-micrometre at the arena's scale);
- each robot's current activity (``place b3 / lower``, ``idle``, ``dead``) and its kind;
- the number of parts placed.

Events are kept with their exact times as they happen: handoffs (succeeded, or failed and
why), placements (with the placement error in mm), activities that failed (and why), robots
that stopped. The compiled model is stored with the log (MuJoCo's binary ``.mjb``, about
50 kB compressed), together with the site plan's framing (its plan-view box, the cache, the
structure's parts), so a log redraws without the blueprint, the site planner or the physics.

On disk (:meth:`StateLog.save`): one compressed ``.npz`` (``numpy.savez_compressed``, no
pickles), ``qpos`` stored column by column so that the parts at rest compress to nothing.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from youbotsim.errors import ConfigError
from youbotsim.trial.record import write_bytes_atomic

#: samples per simulated second
DEFAULT_RATE = 20.0
#: the log format's version
LOG_VERSION = 1
#: the log's file name beside ``record.json``
LOG_NAME = "states.npz"
#: slack of the sample-instant comparison [s]
_EPS = 1e-9


@dataclass
class StateLog:
    """A trial's state log in memory (see the module doc).

    Attributes:
        t: sample times [s], (T,).
        qpos: the scene's qpos at each sample, (T, nq) float32.
        activity: index into ``strings`` of each robot's activity text, (T, R).
        kind: index into ``strings`` of each robot's activity kind (``place``, ``handoff``,
            ``travel``, ``idle``, ``dead``, ...), (T, R).
        placed: parts placed at each sample, (T,).
        strings: the texts the indices point at.
        events: (t [s], kind, text, robots, part) tuples, in time order; ``kind`` is one of
            ``handoff_ok``, ``handoff_failed``, ``placed``, ``activity_failed``, ``stopped``,
            ``end``.
        meta: blueprint, seed, robots, roles, parts, rate, the site's framing, the MuJoCo
            version that wrote it (``mujoco``; absent in older logs).
        model_mjb: the compiled model as MuJoCo's binary file.
        source: the file it was loaded from (``""`` for a log in memory), for messages.
    """

    t: np.ndarray
    qpos: np.ndarray
    activity: np.ndarray
    kind: np.ndarray
    placed: np.ndarray
    strings: list[str]
    events: list[tuple[float, str, str, str, str]]
    meta: dict[str, Any]
    model_mjb: bytes = field(repr=False)
    source: str = field(default="", repr=False, compare=False)

    @property
    def robots(self) -> list[str]:
        return list(self.meta["robots"])

    @property
    def duration(self) -> float:
        return float(self.t[-1]) if len(self.t) else 0.0

    def index_at(self, t: float) -> int:
        """The sample shown at time ``t`` [s]: the last one at or before it."""
        i = int(np.searchsorted(self.t, t + _EPS, side="right")) - 1
        return min(max(i, 0), len(self.t) - 1)

    def activity_at(self, i: int, robot: int) -> str:
        return self.strings[int(self.activity[i, robot])]

    def kind_at(self, i: int, robot: int) -> str:
        return self.strings[int(self.kind[i, robot])]

    def model(self) -> Any:
        """The compiled model (``mujoco.MjModel``) from the stored binary.

        Raises:
            ConfigError: MuJoCo cannot load it (a binary of another MuJoCo version, or a
                damaged one), naming the log's file and both versions when they differ.
        """
        import mujoco

        heard: list[str] = []
        before = mujoco.get_mju_user_warning()
        # MuJoCo's own handler would print the cause and write MUJOCO_LOG.TXT: keep it for the message
        mujoco.set_mju_user_warning(lambda text: heard.append(" ".join(str(text).split())))
        try:
            with tempfile.TemporaryDirectory() as tmp:
                path = Path(tmp) / "model.mjb"
                path.write_bytes(self.model_mjb)
                return mujoco.MjModel.from_binary_path(str(path))
        except (ValueError, RuntimeError) as exc:
            saved = self.meta.get("mujoco")
            if saved and saved != mujoco.__version__:
                why = f"it was saved by MuJoCo {saved} and this is MuJoCo {mujoco.__version__}"
            else:
                why = ("it was saved by another MuJoCo version (older logs do not say which; this is "
                       f"MuJoCo {mujoco.__version__}) or it is damaged") if not saved else "it is damaged"
            cause = "; ".join(heard[:2]) or " ".join(str(exc).split())
            raise ConfigError(self.source or "state log", "model_mjb",
                              f"MuJoCo cannot load the model stored in the log: {why} ({cause}); "
                              "rerun the trial to record it again") from None
        finally:
            mujoco.set_mju_user_warning(before)

    # ------------------------------------------------------------------ files
    def arrays(self) -> dict[str, np.ndarray]:
        ev = list(zip(*self.events)) if self.events else [(), (), (), (), ()]
        return {
            "version": np.array(LOG_VERSION),
            "t": np.asarray(self.t, np.float64),
            "qpos_T": np.ascontiguousarray(np.asarray(self.qpos, np.float32).T),
            "activity": np.asarray(self.activity, np.int32),
            "kind": np.asarray(self.kind, np.int32),
            "placed": np.asarray(self.placed, np.int32),
            "strings": np.array(self.strings, dtype=str),
            "ev_t": np.array(ev[0], np.float64),
            "ev_kind": np.array(ev[1], dtype=str),
            "ev_text": np.array(ev[2], dtype=str),
            "ev_robots": np.array(ev[3], dtype=str),
            "ev_part": np.array(ev[4], dtype=str),
            "meta": np.array(json.dumps(self.meta)),
            "model_mjb": np.frombuffer(self.model_mjb, np.uint8),
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the log (compressed ``.npz``) atomically; returns the path."""
        return write_bytes_atomic(path, self.to_bytes())

    def to_bytes(self) -> bytes:
        """The ``.npz`` file's content (for a worker process that sends it to its parent)."""
        import io

        buf = io.BytesIO()
        np.savez_compressed(buf, **self.arrays())
        return buf.getvalue()

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> "StateLog":
        """Read a log: a ``.npz`` file, a folder holding ``states.npz``, or an experiment's
        trial by its record (``TRIAL.json``) or stem, with ``TRIAL.states.npz`` beside it.

        Raises:
            ConfigError: no log there, or not a state log (one line naming the file).
        """
        p = Path(path)
        if p.is_dir():
            p = p / LOG_NAME
        elif not p.name.endswith(".npz"):
            # an experiment's trial named by its record or its stem: the log beside it
            beside = p.with_name((p.name[:-5] if p.name.endswith(".json") else p.name) + ".states.npz")
            if beside.is_file():
                p = beside
            elif p.is_file():
                raise ConfigError(str(p), None, "is not a state log (a trial's log is DIR/states.npz, or "
                                                "TRIAL.states.npz beside an experiment's TRIAL.json)")
        if not p.is_file():
            raise ConfigError(str(p), None, "no state log (youbotsim run writes DIR/states.npz unless --no-states)")
        try:
            with np.load(p, allow_pickle=False) as z:
                if int(z["version"]) != LOG_VERSION:
                    raise ConfigError(str(p), "version", f"state log version {int(z['version'])}, "
                                                          f"this youbotsim reads {LOG_VERSION}")
                events = list(zip(z["ev_t"].tolist(), z["ev_kind"].tolist(), z["ev_text"].tolist(),
                                  z["ev_robots"].tolist(), z["ev_part"].tolist()))
                log = cls(t=z["t"], qpos=np.ascontiguousarray(z["qpos_T"].T), activity=z["activity"],
                          kind=z["kind"], placed=z["placed"], strings=z["strings"].tolist(), events=events,
                          meta=json.loads(str(z["meta"])), model_mjb=z["model_mjb"].tobytes(), source=str(p))
        except ConfigError:
            raise
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as exc:
            # numpy's own words suggest loading pickles, which a state log never holds
            why = ("not a .npz archive of arrays" if isinstance(exc, (ValueError, EOFError, zipfile.BadZipFile))
                   else f"{type(exc).__name__}: {exc}")
            raise ConfigError(str(p), None, f"is damaged or not a youbotsim state log ({why})") from None
        if not len(log.t):
            raise ConfigError(str(p), "t", "the state log holds no samples")
        t = np.asarray(log.t, dtype=float)
        if not (np.all(np.isfinite(t)) and np.all(np.diff(t) > 0.0)):
            raise ConfigError(str(p), "t", "the sample times are not finite and increasing: the log is damaged")
        if log.qpos.ndim != 2 or len(log.qpos) != len(t):
            raise ConfigError(str(p), "qpos", f"positions of shape {log.qpos.shape} for {len(t)} samples: the log "
                                              "is damaged (one row of positions per sample)")
        finite = np.isfinite(log.qpos).all(axis=1)
        if not finite.all():
            k = int(np.argmin(finite))
            raise ConfigError(str(p), "qpos", f"sample {k} (t = {t[k]:.2f} s) holds non-finite positions: "
                                              "the log is damaged (a trial logs no state it found non-finite)")
        log.model()  # a few ms: a model MuJoCo cannot load is refused here, not in the renderer
        return log


def _model_binary(model: Any) -> bytes:
    import mujoco

    buf = np.zeros(mujoco.mj_sizeModel(model), np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return buf.tobytes()


def activity_of(ex: Any, name: str) -> tuple[str, str]:
    """(kind, text) of what robot ``name`` is doing now (read only)."""
    if name in ex.dead:
        return "dead", "stopped (failure)"
    run = ex.running.get(name)
    if run is None:
        aside = ex.aside_of(name)
        return (aside.kind, f"{aside.kind} {aside.detail}") if aside is not None else ("idle", "idle")
    rec = run.record
    phase = run.skill.phase if run.skill is not None else ""
    text = " ".join(s for s in (rec.kind, rec.detail) if s) + (f" / {phase}" if phase else "")
    return rec.kind, text


class StateLogger:
    """Builds a :class:`StateLog` while a trial runs (reads only; see the module doc).

    Args:
        scene: the trial's :class:`~youbotsim.physics.scene.TeamScene`.
        site: its :class:`~youbotsim.site.plan.SitePlan`.
        ex: the :class:`~youbotsim.executor.team.TeamExecutor`.
        meta: extra metadata (blueprint, seed, ...).
        rate: samples per simulated second.
    """

    def __init__(self, scene: Any, site: Any, ex: Any, meta: dict[str, Any], rate: float = DEFAULT_RATE) -> None:
        if not rate > 0:
            raise ConfigError("state log", "rate", f"must be > 0, got {rate!r}")
        self.rate = float(rate)
        self._ex = ex
        self._names = list(ex.team.names)
        self._t: list[float] = []
        self._q: list[np.ndarray] = []
        self._act: list[list[int]] = []
        self._kind: list[list[int]] = []
        self._placed: list[int] = []
        self._strings: dict[str, int] = {}
        self.events: list[tuple[float, str, str, str, str]] = []
        self._k = 0
        self._seen_place: set[str] = set()
        self._seen_handoff: set[int] = set()
        self._seen_dead: set[str] = set()
        self._act_cursor = {n: 0 for n in self._names}
        self._mjb = _model_binary(scene.model)
        roles = {n: ex.agents[n].role for n in self._names}
        (x0, y0), (x1, y1) = site.extent()
        import mujoco

        self.meta = dict(meta, mujoco=mujoco.__version__, robots=self._names, roles=[roles[n] for n in self._names], rate=self.rate,
                         n_parts=len(ex.blueprint), extent=[[x0, y0], [x1, y1]],
                         cache_center=list(site.cache_center), cache_half=list(site.cache_half),
                         structure=[list(map(float, p.pose.position)) for p in ex.blueprint],
                         part_ids=[p.id for p in ex.blueprint],
                         cache_slots=[list(map(float, s.p_world_grasp)) for s in scene.cache.slots])

    def _sid(self, text: str) -> int:
        i = self._strings.get(text)
        if i is None:
            i = self._strings[text] = len(self._strings)
        return i

    def append(self, world: Any) -> None:
        """Called after every control period: a sample when one is due, and the new events."""
        t = float(world.t)
        if (self._k / self.rate) > t + _EPS:
            return
        while self._k / self.rate <= t + _EPS:
            self._k += 1
        ex = self._ex
        self._t.append(t)
        self._q.append(np.asarray(world.data.qpos, np.float32).copy())
        acts = [activity_of(ex, n) for n in self._names]
        self._kind.append([self._sid(k) for k, _ in acts])
        self._act.append([self._sid(a) for _, a in acts])
        self._placed.append(len(ex.placements))
        self._collect_events()

    def _collect_events(self) -> None:
        ex, ev = self._ex, self.events
        for pid, pl in ex.placements.items():
            if pid not in self._seen_place:
                self._seen_place.add(pid)
                ev.append((float(pl.t), "placed", f"{pl.robot} placed {pid}: error {1000 * pl.error_at_place[0]:.1f} mm",
                           pl.robot, pid))
        for i, h in enumerate(ex.handoffs):
            if i not in self._seen_handoff and h.success is not None:
                self._seen_handoff.add(i)
                t = float(h.t1 if h.t1 is not None else h.t0)
                who = f"{h.giver} -> {h.receiver}"
                if h.success:
                    ev.append((t, "handoff_ok", f"handoff {h.part} {who}: ok", f"{h.giver},{h.receiver}", h.part))
                else:
                    why = h.truth_reason or h.receiver_reason or h.giver_reason or "unknown"
                    ev.append((t, "handoff_failed", f"handoff {h.part} {who} FAILED: {why}",
                               f"{h.giver},{h.receiver}", h.part))
        for name in self._names:
            log = ex.activity_log[name]
            k = self._act_cursor[name]
            while k < len(log) and log[k].t1 is not None:
                r = log[k]
                if r.ok is False and r.kind != "handoff":
                    ev.append((float(r.t1), "activity_failed",
                               f"{name} {r.kind} {r.detail} failed: {r.reason or 'unknown'}".replace("  ", " "), name, ""))
                k += 1
            self._act_cursor[name] = k
            if name in ex.dead and name not in self._seen_dead:
                self._seen_dead.add(name)
                ev.append((float(ex.world.t), "stopped", f"{name} stopped (failure)", name, ""))

    def finish(self, world: Any, outcome: str) -> StateLog:
        """The last sample (the trial's end), the last events and the outcome; the log."""
        t = float(world.t)
        if not self._t or self._t[-1] < t - _EPS:
            self._k = int(np.floor(t * self.rate + 1e-6))  # force a sample now
            self.append(world)
        self._collect_events()
        self.events.sort(key=lambda e: e[0])
        self.events.append((t, "end", outcome, "", ""))
        return self.log()

    def log(self) -> StateLog:
        """The log so far."""
        strings = [s for s, _ in sorted(self._strings.items(), key=lambda kv: kv[1])]
        R = len(self._names)
        return StateLog(
            t=np.array(self._t, np.float64),
            qpos=np.array(self._q, np.float32).reshape(len(self._t), -1),
            activity=np.array(self._act, np.int32).reshape(len(self._t), R),
            kind=np.array(self._kind, np.int32).reshape(len(self._t), R),
            placed=np.array(self._placed, np.int32), strings=strings, events=sorted(self.events, key=lambda e: e[0]),
            meta=dict(self.meta), model_mjb=self._mjb)


def robot_labels(meta: dict[str, Any]) -> Sequence[str]:
    """``youbot0 (assembly)`` per robot, in log order."""
    return [f"{n} ({r})" for n, r in zip(meta["robots"], meta["roles"])]
