"""Export a trial's state log (:mod:`youbotsim.trial.statelog`) to a Rerun recording (``.rrd``).

Two halves:

- :func:`records` turns a log into a sequence of :class:`Record` (time, entity path, kind, data),
  in plain numpy, without Rerun (tested without it installed):

  - the geometry once (``t`` is ``None``: static): each visible geom (groups 0-2, alpha > 0, as
    MuJoCo's viewer shows them) at ``world/<body>/geoms/<k>`` with its pose in the body and its
    shape (``box``, ``sphere``, ``ellipsoid``, ``capsule``, ``cylinder``, ``mesh`` from the model's
    vertices and faces; a plane as a thin box over the site) and colour;
  - each body's **world pose** (``transform``) at ``world/<body>``, from ``mj_kinematics`` on the
    logged ``qpos``: bodies welded to the world once (static), the others at every sample where
    they moved more than :data:`POSE_TOL_M` / :data:`POSE_TOL_RAD` since the last pose logged
    (Rerun shows the latest pose at or before the scrubbed time, so nothing is lost);
  - each robot's activity (``text`` at ``robots/<name>/activity``) whenever it changes;
  - the parts placed (``scalar`` at ``stats/parts_placed``);
  - the events (``text`` at ``events``, with a level: handoff failures and failed activities
    ``WARN``, stopped robots ``ERROR``) and a labelled marker (``point``) in the 3D scene at
    ``world/event_markers/...``: a placement at the part's blueprint position (kept), a handoff at
    the part's position then (cleared :data:`HANDOFF_MARKER_S` later).

- :func:`write_rrd` writes records to a file with ``rerun-sdk`` (the optional extra ``rerun``),
  on the timeline :data:`TIMELINE` in simulated seconds; body poses go in as columns.
"""

from __future__ import annotations

import os
import re
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from youbotsim.errors import ConfigError
from youbotsim.trial.statelog import StateLog

#: the timeline the recording is scrubbed on [s of simulated time]
TIMELINE = "sim_time"
#: a body's pose is logged again when it moved more than this [m] ...
POSE_TOL_M = 1e-5
#: ... or turned more than this [rad] since the pose last logged
POSE_TOL_RAD = 1e-4
#: a robot's label floats this high over its base [m]
LABEL_HEIGHT_M = 0.7
#: a handoff's marker stays this long in the 3D view [s]
HANDOFF_MARKER_S = 10.0
#: how to install the optional extra
INSTALL_HINT = "pip install 'youbotsim[rerun]' (or pip install rerun-sdk)"
#: event kind -> text log level
EVENT_LEVEL = {"handoff_ok": "INFO", "placed": "INFO", "handoff_failed": "WARN", "activity_failed": "WARN",
               "stopped": "ERROR", "end": "INFO"}
#: marker colours (RGBA 0-255)
_GREEN, _RED, _BLUE, _WHITE = (40, 200, 60, 255), (230, 40, 40, 255), (40, 120, 255, 255), (240, 240, 240, 255)
#: MuJoCo geom types
_PLANE, _HFIELD, _SPHERE, _CAPSULE, _ELLIPSOID, _CYLINDER, _BOX, _MESH = range(8)
#: MuJoCo's default geom colour (a material's colour wins over it)
_DEFAULT_RGBA = (0.5, 0.5, 0.5, 1.0)


@dataclass(frozen=True)
class Record:
    """One thing to log: at time ``t`` [s] (``None``: static), on ``path``, of ``kind``
    (``transform``, ``box``, ``sphere``, ``ellipsoid``, ``capsule``, ``cylinder``, ``mesh``,
    ``text``, ``point``, ``scalar``, ``clear``, ``view_coordinates``), with ``data`` (numpy arrays,
    numbers, strings)."""

    t: float | None
    path: str
    kind: str
    data: dict[str, Any]


def path_part(name: str) -> str:
    """A MuJoCo name as Rerun entity-path parts: ``/`` separates parts, other characters than
    letters, digits, ``_``, ``-`` and ``.`` become ``_``, empty parts are dropped."""
    parts = [re.sub(r"[^A-Za-z0-9_.\-]", "_", p) for p in name.split("/") if p]
    return "/".join(parts)


def body_paths(model: Any) -> list[str]:
    """The entity path of every body: ``world`` for body 0, ``world/<name>`` for the others."""
    import mujoco

    out = ["world"]
    for b in range(1, model.nbody):
        name = path_part(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or "") or f"body_{b}"
        out.append(f"world/{name}")
    return out


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray([wxyz[1], wxyz[2], wxyz[3], wxyz[0]], np.float32)


def _rgba(model: Any, g: int) -> np.ndarray:
    rgba = np.asarray(model.geom_rgba[g], float)
    mat = int(model.geom_matid[g])
    if mat >= 0 and np.allclose(rgba, _DEFAULT_RGBA):
        rgba = np.asarray(model.mat_rgba[mat], float)
    return np.clip(np.round(255 * rgba), 0, 255).astype(np.uint8)


def geom_records(model: Any, paths: list[str], extent: Any = None) -> Iterator[Record]:
    """The static geometry: one record a visible geom (see the module doc)."""
    for g in range(model.ngeom):
        typ, rgba = int(model.geom_type[g]), _rgba(model, g)
        if int(model.geom_group[g]) > 2 or rgba[3] == 0 or typ == _HFIELD:
            continue
        size = np.asarray(model.geom_size[g], np.float32)
        pos, quat = np.asarray(model.geom_pos[g], np.float32), _xyzw(model.geom_quat[g])
        data: dict[str, Any] = {"translation": pos, "quaternion": quat, "rgba": rgba}
        kind = {_SPHERE: "sphere", _CAPSULE: "capsule", _ELLIPSOID: "ellipsoid", _CYLINDER: "cylinder",
                _BOX: "box", _MESH: "mesh", _PLANE: "box"}[typ]
        if typ == _SPHERE:
            data["half_sizes"] = np.full(3, size[0], np.float32)
        elif typ in (_CAPSULE, _CYLINDER):
            data.update(radius=float(size[0]), length=float(2 * size[1]))
        elif typ in (_ELLIPSOID, _BOX):
            data["half_sizes"] = size.copy()
        elif typ == _PLANE:
            data["half_sizes"] = _plane_half(size, extent)
            data["translation"] = pos + np.array([0, 0, -0.001], np.float32)  # below what stands on it
        else:
            m = int(model.geom_dataid[g])
            v0, nv = int(model.mesh_vertadr[m]), int(model.mesh_vertnum[m])
            f0, nf = int(model.mesh_faceadr[m]), int(model.mesh_facenum[m])
            data.update(vertices=np.asarray(model.mesh_vert[v0:v0 + nv], np.float32),
                        faces=np.asarray(model.mesh_face[f0:f0 + nf], np.uint32))
        yield Record(None, f"{paths[int(model.geom_bodyid[g])]}/geoms/{g}", kind, data)


def _plane_half(size: np.ndarray, extent: Any) -> np.ndarray:
    """Half sizes of a plane drawn as a thin box: its own size, or (infinite plane) the site's."""
    hx, hy = float(size[0]), float(size[1])
    if (hx <= 0 or hy <= 0) and extent is not None:
        (x0, y0), (x1, y1) = extent
        hx = hy = 0.5 * max(x1 - x0, y1 - y0) + 1.0
    return np.array([max(hx, 1.0), max(hy, 1.0), 0.001], np.float32)


def _window(log: StateLog, t_from: float, t_to: float | None) -> tuple[int, int]:
    if t_from > log.duration:
        raise ConfigError("--from", None, f"{t_from:g} s is after the end of the trial ({log.duration:.1f} s)")
    t_to = log.duration if t_to is None else t_to
    if t_to < t_from:
        raise ConfigError("--to", None, f"must not be before --from ({t_from:g} s), got {t_to:g}")
    return log.index_at(t_from), log.index_at(t_to) + 1


def pose_records(log: StateLog, model: Any, paths: list[str], a: int, b: int,
                 positions: dict[str, np.ndarray] | None = None) -> Iterator[Record]:
    """Body world poses over samples ``a`` .. ``b - 1`` (static ones once); fills ``positions``
    (body path -> its position at each of those samples, (b - a, 3)) when given, for the markers."""
    import mujoco

    data = mujoco.MjData(model)
    moving = np.array([k for k in range(1, model.nbody) if int(model.body_weldid[k]) != 0], int)
    data.qpos[:] = log.qpos[a]
    mujoco.mj_kinematics(model, data)
    for k in range(1, model.nbody):
        if int(model.body_weldid[k]) == 0:
            yield Record(None, paths[k], "transform", {"translation": data.xpos[k].astype(np.float32),
                                                       "quaternion": _xyzw(data.xquat[k])})
    n = b - a
    P, Q = np.empty((n, len(moving), 3)), np.empty((n, len(moving), 4))
    for j in range(n):
        data.qpos[:] = log.qpos[a + j]
        mujoco.mj_kinematics(model, data)
        P[j], Q[j] = data.xpos[moving], data.xquat[moving]
    if positions is not None:
        positions.update({paths[k]: P[:, c] for c, k in enumerate(moving)})
    keep = np.zeros((n, len(moving)), bool)
    if n:
        keep[0] = True
        last_p, last_q = P[0].copy(), Q[0].copy()
    for j in range(1, n):  # vectorized over the bodies: moved since the pose last logged
        dot = np.minimum(1.0, np.abs(np.einsum("ij,ij->i", Q[j], last_q)))
        moved = (np.abs(P[j] - last_p).max(axis=1) > POSE_TOL_M) | (2.0 * np.arccos(dot) > POSE_TOL_RAD)
        keep[j] = moved
        last_p[moved], last_q[moved] = P[j][moved], Q[j][moved]
    P32, Q32 = P.astype(np.float32), Q[..., [1, 2, 3, 0]].astype(np.float32)
    for j, c in zip(*np.nonzero(keep)):
        yield Record(float(log.t[a + j]), paths[moving[c]], "transform",
                     {"translation": P32[j, c], "quaternion": Q32[j, c]})


def robot_bases(model: Any, robots: list[str], paths: list[str]) -> dict[int, str]:
    """Robot index -> entity path of the body its ``<name>/base_yaw`` joint moves (robots
    without that joint get no label in the 3D view)."""
    import mujoco

    out = {}
    for r, name in enumerate(robots):
        j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{name}/base_yaw")
        if j >= 0:
            out[r] = paths[int(model.jnt_bodyid[j])]
    return out


def activity_records(log: StateLog, a: int, b: int, bases: dict[int, str] | None = None) -> Iterator[Record]:
    """Each robot's activity when it changes (a text log, and a label :data:`LABEL_HEIGHT_M` over
    its base in the 3D view when ``bases`` names it), and the parts placed (samples ``a`` .. ``b - 1``)."""
    bases = bases or {}
    roles = log.meta.get("roles", [""] * len(log.robots))
    last: dict[int, str] = {}
    placed = None
    for i in range(a, b):
        t = float(log.t[i])
        for r, name in enumerate(log.robots):
            text = log.activity_at(i, r)
            if last.get(r) != text:
                last[r] = text
                level = "ERROR" if log.kind_at(i, r) == "dead" else "INFO"
                yield Record(t, f"robots/{path_part(name)}/activity", "text", {"text": text, "level": level})
                if r in bases:
                    yield Record(t, f"{bases[r]}/label", "point", {
                        "position": np.array([0.0, 0.0, LABEL_HEIGHT_M], np.float32), "radius": 0.01,
                        "label": f"{name} ({roles[r]}): {text}", "rgba": _RED if level == "ERROR" else _WHITE})
        if placed != int(log.placed[i]):
            placed = int(log.placed[i])
            yield Record(t, "stats/parts_placed", "scalar", {"value": float(placed)})


def event_records(log: StateLog, t0: float, t1: float,
                  positions: dict[str, np.ndarray], body_of_part: dict[str, str]) -> Iterator[Record]:
    """The events between ``t0`` and ``t1`` as text entries and 3D markers (see the module doc)."""
    targets = dict(zip(log.meta.get("part_ids", []), log.meta.get("structure", [])))
    n_handoff = 0
    for t, kind, text, robots, part in log.events:
        if not t0 - 1e-9 <= t <= t1 + 1e-9:
            continue
        level = EVENT_LEVEL.get(kind, "INFO")
        if kind == "end" and text.startswith("failure"):
            level = "WARN"
        yield Record(float(t), "events", "text", {"text": f"[{kind}] {text}", "level": level})
        if kind == "placed" and part in targets:
            yield Record(float(t), f"world/event_markers/placed/{path_part(part)}", "point",
                         {"position": np.asarray(targets[part], np.float32), "label": text, "rgba": _BLUE})
        elif kind.startswith("handoff") and body_of_part.get(part) in positions:
            i = min(log.index_at(t) - log.index_at(t0), len(positions[body_of_part[part]]) - 1)
            path = f"world/event_markers/handoff/{n_handoff}"
            n_handoff += 1
            yield Record(float(t), path, "point", {"position": positions[body_of_part[part]][i].astype(np.float32),
                                                   "label": text, "rgba": _GREEN if kind == "handoff_ok" else _RED})
            yield Record(float(t) + HANDOFF_MARKER_S, path, "clear", {})


def _part_bodies(log: StateLog, paths: list[str]) -> dict[str, str]:
    """Event part names (``beam_01/``, a part's name prefix in the scene) -> body path."""
    out: dict[str, str] = {}
    for part in {e[4] for e in log.events if e[4]}:
        prefix = "world/" + path_part(part)
        hits = [p for p in paths[1:] if p == prefix or p.startswith(prefix + "/")]
        if hits:
            out[part] = hits[0]
    return out


def records(log: StateLog, t_from: float = 0.0, t_to: float | None = None) -> list[Record]:
    """The log as records (static ones first, then in time order), between ``t_from`` and
    ``t_to`` [s] (default: the whole trial).

    Raises:
        ConfigError: ``t_to`` before ``t_from``, or ``t_from`` after the end of the log.
    """
    model = log.model()
    if model.nq != log.qpos.shape[1]:
        raise ConfigError("state log", "qpos", f"{log.qpos.shape[1]} values a sample for a model with nq = {model.nq}")
    a, b = _window(log, t_from, t_to)
    paths = body_paths(model)
    positions: dict[str, np.ndarray] = {}
    out = [Record(None, "world", "view_coordinates", {"up": "+Z"})]
    out += geom_records(model, paths, log.meta.get("extent"))
    out += pose_records(log, model, paths, a, b, positions)
    out += activity_records(log, a, b, robot_bases(model, log.robots, paths))
    out += event_records(log, float(log.t[a]), float(log.t[b - 1]), positions, _part_bodies(log, paths))
    static = [r for r in out if r.t is None]
    timed = sorted((r for r in out if r.t is not None), key=lambda r: r.t)  # stable: kinds keep their order
    return static + timed


# ---------------------------------------------------------------------------------------- rerun
def import_rerun() -> Any:
    """``rerun`` (rerun-sdk), or a ConfigError saying how to install it."""
    try:
        import rerun
    except ImportError:
        raise ConfigError("export-rerun", None, f"rerun-sdk is not installed: {INSTALL_HINT}") from None
    return rerun


def _archetype(rr: Any, rec: Record) -> Any:
    d = rec.data
    solid = rr.components.FillMode.Solid
    if rec.kind == "box":
        return rr.Boxes3D(half_sizes=[d["half_sizes"]], colors=[d["rgba"]], fill_mode=solid)
    if rec.kind in ("sphere", "ellipsoid"):
        return rr.Ellipsoids3D(half_sizes=[d["half_sizes"]], colors=[d["rgba"]], fill_mode=solid)
    if rec.kind == "capsule":  # Rerun's capsule runs from its origin along +z
        return rr.Capsules3D(lengths=[d["length"]], radii=[d["radius"]], colors=[d["rgba"]],
                             translations=[[0.0, 0.0, -0.5 * d["length"]]])
    if rec.kind == "cylinder":  # centred, along z, like MuJoCo's
        return rr.Cylinders3D(lengths=[d["length"]], radii=[d["radius"]], colors=[d["rgba"]], fill_mode=solid)
    if rec.kind == "mesh":
        return rr.Mesh3D(vertex_positions=d["vertices"], triangle_indices=d["faces"], albedo_factor=d["rgba"])
    if rec.kind == "text":
        return rr.TextLog(d["text"], level=getattr(rr.TextLogLevel, d["level"]))
    if rec.kind == "point":
        return rr.Points3D([d["position"]], labels=[d["label"]], colors=[d["rgba"]], radii=[d.get("radius", 0.04)])
    if rec.kind == "scalar":
        return rr.Scalars(d["value"])
    if rec.kind == "clear":
        return rr.Clear(recursive=False)
    raise ValueError(f"unknown record kind {rec.kind!r}")


def write_rrd(recs: list[Record], out: str | os.PathLike[str], name: str = "youbotsim") -> Path:
    """Write ``recs`` to the Rerun file ``out`` (atomically: a temporary file renamed); returns it."""
    rr = import_rerun()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp")
    os.close(fd)
    try:
        rec_stream = rr.RecordingStream(name, recording_id=f"{name}-{time.time_ns()}")
        rec_stream.save(tmp, default_blueprint=_layout(rr))
        _send(rr, rec_stream, recs)
        rec_stream.flush()
        rec_stream.disconnect()
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return out


def _layout(rr: Any) -> Any:
    """The viewer's default layout: the 3D scene, beside the events, the activities and the count."""
    import rerun.blueprint as rrb

    return rrb.Blueprint(rrb.Horizontal(
        rrb.Spatial3DView(origin="world", name="scene"),
        rrb.Vertical(rrb.TextLogView(origin="events", name="events"),
                     rrb.TextLogView(origin="robots", name="activities"),
                     rrb.TimeSeriesView(origin="stats", name="parts placed")),
        column_shares=[3, 2]))


def _send(rr: Any, stream: Any, recs: list[Record]) -> None:
    poses: dict[str, tuple[list[float], list[np.ndarray], list[np.ndarray]]] = {}
    for rec in recs:
        if rec.kind == "transform" and rec.t is not None:  # columns, sent at the end
            ts, ps, qs = poses.setdefault(rec.path, ([], [], []))
            ts.append(rec.t)
            ps.append(rec.data["translation"])
            qs.append(rec.data["quaternion"])
            continue
        if rec.kind == "view_coordinates":
            stream.log(rec.path, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            continue
        if rec.t is not None:
            stream.set_time(TIMELINE, duration=rec.t)
        if "translation" in rec.data and rec.kind != "transform":  # a geom's pose in its body
            stream.log(rec.path, rr.Transform3D(translation=rec.data["translation"],
                                                quaternion=rec.data["quaternion"]), static=True)
        if rec.kind == "transform":
            stream.log(rec.path, rr.Transform3D(translation=rec.data["translation"],
                                                quaternion=rec.data["quaternion"]), static=True)
        else:
            stream.log(rec.path, _archetype(rr, rec), static=rec.t is None)
    for path, (ts, ps, qs) in poses.items():
        stream.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=np.asarray(ts))],
                            columns=rr.Transform3D.columns(translation=np.asarray(ps), quaternion=np.asarray(qs)))
