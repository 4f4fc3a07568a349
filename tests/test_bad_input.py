"""Bad input to every command, run as a user runs it (``python -m youbotsim ...`` in a
subprocess): exit code 2, exactly one line on stderr naming the file, flag, part or field, no
traceback, and an answer in bounded time (the timeout catches a hang; it is not a speed
assertion). Each case stands for a class of input (see the README's "Bounds" paragraph).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

import youbotsim
from conftest import blueprint_file

#: generous: a refusal takes a second or two; only a hang or work started by mistake takes this
TIMEOUT = 60.0
SRC = str(Path(youbotsim.__file__).resolve().parents[1])

CUBES = """\
name: cubes
part_types:
  cube: {{model: cube_blue.xml, size: [{s}, {s}, {s}], tau: 20.0, supply: {supply}, grip_width: {s}}}
parts:
  - {{id: a, type: cube, position: [0.0, 0.0, {z}]}}
"""

LAUGHS = "".join(
    f"{pad}- &{a} [{', '.join([prev] * 9)}]\n"
    for pad, a, prev in [("  ", chr(97 + k), f"*{chr(96 + k)}" if k else '"lol"') for k in range(9)]
)

#: name -> content of the bad files every case may use (created in the test's folder)
FILES: dict[str, str] = {
    "bomb_name.yaml": "name:\n" + LAUGHS + "part_types: {}\nparts: []\n",
    "bomb_position.yaml": CUBES.format(s=0.04, supply=2, z=0.02)
    + "  - id: b\n    type: cube\n    position:\n" + LAUGHS.replace("  - ", "      - "),
    "recursive.yaml": "name: &x [*x]\npart_types: {}\nparts: []\n",
    "deep.yaml": "name: " + "[" * 200 + "]" * 200 + "\npart_types: {}\nparts: []\n",
    "bigint.yaml": CUBES.format(s=0.04, supply="9" * 5000, z=0.02),
    "baddate.yaml": "name: 2001-02-30\npart_types: {}\nparts: []\n",
    "tabname.yaml": CUBES.format(s=0.04, supply=2, z=0.02).replace("name: cubes", 'name: "a\\tb"'),
    "longid.yaml": CUBES.format(s=0.04, supply=2, z=0.02).replace("id: a", "id: " + "a" * 10000),
    "slab.yaml": CUBES.format(s=0.04, supply=2, z=0.02).replace("[0.04, 0.04, 0.04]", "[10.0, 10.0, 0.04]")
    .replace("grip_width: 0.04", "grip_width: 0.04"),
    "tiny.yaml": CUBES.format(s=0.002, supply=2, z=0.001),
    "wrongmodel.yaml": CUBES.format(s=0.04, supply=2, z=0.02).replace("cube_blue.xml", "beam.xml"),
    "supply2000.yaml": CUBES.format(s=0.04, supply=2000, z=0.02),
    "supply100000.yaml": CUBES.format(s=0.04, supply=100000, z=0.02),
    "afile": "an existing file\n",
    "afile.json": '{"schema": "something else"}\n',
}


@dataclass(frozen=True)
class Case:
    """One bad input: the command line and the words its one stderr line must hold."""

    id: str
    argv: tuple[str, ...]
    needles: tuple[str, ...] = ()


SQUARE = str(blueprint_file("square"))
AIRPLANE = str(blueprint_file("airplane"))

CASES = [
    # -- validate: bounded reading, bounded YAML, messages without huge reprs
    Case("validate-bomb-name", ("validate", "bomb_name.yaml"), ("bomb_name.yaml", "'name'", "alias")),
    Case("validate-bomb-position", ("validate", "bomb_position.yaml"), ("part 'b'", "'position'", "alias")),
    Case("validate-recursive-alias", ("validate", "recursive.yaml"), ("'name'", "alias")),
    Case("validate-too-deep", ("validate", "deep.yaml"), ("deep.yaml",)),
    Case("validate-dev-zero", ("validate", "/dev/zero"), ("/dev/zero", "device")),
    Case("validate-huge-file", ("validate", "huge.yaml"), ("huge.yaml", "bytes")),
    Case("validate-directory", ("validate", "."), ("directory",)),
    Case("validate-missing", ("validate", "nothing.yaml"), ("nothing.yaml", "no such file")),
    Case("validate-bigint", ("validate", "bigint.yaml"), ("part type 'cube'", "'supply'", "digits")),
    Case("validate-bad-date", ("validate", "baddate.yaml"), ("'name'", "line 1")),
    Case("validate-unprintable-name", ("validate", "tabname.yaml"), ("'name'", "printable")),
    Case("validate-long-id", ("validate", "longid.yaml"), ("'id'", "200 characters")),
    Case("validate-supply-over-bound", ("validate", "supply-huge.yaml"), ("'supply'", "1000000")),
    # -- validate --physical: what the scene or the gripper cannot hold
    Case("physical-slab", ("validate", "--physical", "slab.yaml"), ("part type 'cube'", "'size'", "154 mm")),
    Case("physical-tiny", ("validate", "--physical", "tiny.yaml"), ("part type 'cube'", "'grip_width'", "14 mm")),
    Case("physical-supply", ("validate", "--physical", "supply2000.yaml"), ("'supply'", "999")),
    Case("physical-airplane", ("validate", "--physical", AIRPLANE), ("'model'", "models/parts")),
    Case("physical-wrong-model", ("validate", "--physical", "wrongmodel.yaml"), ("'size'", "collision box")),
    Case("validate-symlink-loop", ("validate", "loop.yaml"), ("loop.yaml",)),
    Case("validate-robots-huge", ("validate", "--physical", "--robots", "1000", SQUARE), ("--robots",)),
    # -- figure2
    Case("figure2-runs-huge", ("figure2", "--runs", "99999999999999999999", "--out", "f2"), ("--runs",)),
    Case("figure2-runs-zero", ("figure2", "--runs", "0", "--out", "f2"), ("--runs",)),
    Case("figure2-seed-huge", ("figure2", "--runs", "1", "--seed", "9" * 30, "--out", "f2"), ("--seed",)),
    Case("figure2-seed-negative", ("figure2", "--runs", "1", "--seed", "-1", "--out", "f2"), ("--seed",)),
    Case("figure2-out-file", ("figure2", "--runs", "1", "--out", "afile"), ("--out", "afile")),
    Case("figure2-out-proc", ("figure2", "--runs", "1", "--out", "/proc/x"), ("--out", "/proc/x")),
    Case("figure2-blueprint-bomb", ("figure2", "--runs", "1", "--blueprint", "bomb_name.yaml", "--out", "f2"),
         ("bomb_name.yaml", "alias")),
    # -- render
    Case("render-robots-huge", ("render", SQUARE, "--robots", "100000", "--out", "a.png"), ("--robots",)),
    Case("render-robots-zero", ("render", SQUARE, "--robots", "0", "--out", "a.png"), ("--robots",)),
    Case("render-out-dir", ("render", SQUARE, "--out", "x.png"), ("--out", "x.png", "folder")),
    Case("render-out-proc", ("render", SQUARE, "--out", "/proc/x.png"), ("--out", "/proc")),
    Case("render-width-huge", ("render", SQUARE, "--width", "100000", "--out", "a.png"), ("100000",)),
    Case("render-supply-100000", ("render", "supply100000.yaml", "--out", "a.png"), ("'supply'", "999")),
    Case("render-supply-2000", ("render", "supply2000.yaml", "--out", "a.png"), ("'supply'", "999")),
    Case("render-slab", ("render", "slab.yaml", "--out", "a.png"), ("'size'", "154 mm")),
    Case("render-tiny", ("render", "tiny.yaml", "--out", "a.png"), ("'grip_width'", "14 mm")),
    Case("render-out-suffix", ("render", SQUARE, "--out", "a.jpg"), ("--out", ".png")),
    Case("render-out-under-file", ("render", SQUARE, "--out", "afile/a.png"), ("--out", "afile")),
    # -- run
    Case("run-assembly-huge", ("run", SQUARE, "--assembly", "1000000", "--out", "r"), ("--assembly",)),
    Case("run-seed-negative", ("run", SQUARE, "--seed", "-1", "--out", "r"), ("--seed",)),
    Case("run-out-file", ("run", SQUARE, "--out", "afile"), ("--out", "afile")),
    Case("run-out-proc", ("run", SQUARE, "--out", "/proc/x"), ("--out", "/proc/x")),
    Case("run-max-time-huge", ("run", SQUARE, "--max-time", "1e12", "--out", "r"), ("--max-time",)),
    Case("run-max-time-twice", ("run", SQUARE, "--max-time", "20", "--set", "trial.max_time=10", "--out", "r"),
         ("'trial.max_time'", "--max-time", "one of the two")),
    Case("run-robot-stopped-twice", ("run", SQUARE, "--fail", "youbot1@10", "--fail", "youbot1@20", "--out", "r"),
         ("'youbot1'", "stopped twice")),
    Case("video-of-a-record", ("video", "afile.json", "--out", "v.mp4"), ("afile.json", "is not a state log")),
    Case("video-of-a-missing-record", ("video", "missing.json", "--out", "v.mp4"), ("missing.json", "no state log")),
    Case("run-slab", ("run", "slab.yaml", "--out", "r"), ("'size'", "154 mm")),
    Case("run-tiny", ("run", "tiny.yaml", "--out", "r"), ("'grip_width'", "14 mm")),
    Case("run-wrong-model", ("run", "wrongmodel.yaml", "--out", "r"), ("'size'", "collision box")),
    Case("run-set-max-time", ("run", SQUARE, "--set", "trial.max_time=1e12", "--out", "r"), ("trial.max_time",)),
    Case("run-video-dir", ("run", SQUARE, "--video", "--out", "vd"), ("--out", "trial.mp4")),
    Case("run-delivery-zero", ("run", SQUARE, "--delivery", "0", "--out", "r"), ("--delivery",)),
    # -- video (from a trial's state log)
    Case("video-no-log", ("video", ".", "--out", "v.mp4"), ("states.npz", "no state log")),
    Case("video-not-a-log", ("video", "afile", "--out", "v.mp4"), ("afile",)),
    Case("video-size", ("video", ".", "--out", "v.mp4", "--size", "1281x7"), ("--size",)),
    Case("video-size-huge", ("video", ".", "--out", "v.mp4", "--size", "4000x4000"), ("--size",)),
    Case("video-fps-zero", ("video", ".", "--out", "v.mp4", "--fps", "0"), ("--fps",)),
    Case("video-jobs-zero", ("video", ".", "--out", "v.mp4", "--jobs", "0"), ("--jobs",)),
    Case("video-speed-zero", ("video", ".", "--out", "v.mp4", "--speed", "0"), ("--speed", "playback speed")),
    Case("view-no-log", ("view", "vd"), ("states.npz", "no state log")),
    # -- export-rerun (from a trial's state log)
    Case("rerun-no-log", ("export-rerun", ".", "--out", "t.rrd"), ("states.npz", "no state log")),
    Case("rerun-not-a-log", ("export-rerun", "afile", "--out", "t.rrd"), ("afile",)),
    Case("rerun-out-suffix", ("export-rerun", ".", "--out", "t.mp4"), ("--out", ".rrd")),
    Case("rerun-out-proc", ("export-rerun", ".", "--out", "/proc/x.rrd"), ("--out", "/proc")),
    Case("rerun-out-under-file", ("export-rerun", ".", "--out", "afile/t.rrd"), ("--out", "afile")),
    Case("rerun-from-negative", ("export-rerun", ".", "--out", "t.rrd", "--from", "-3"), ("--from",)),
    Case("rerun-to-before-from", ("export-rerun", ".", "--out", "t.rrd", "--from", "9", "--to", "3"), ("--to",)),
    Case("rerun-to-nan", ("export-rerun", ".", "--out", "t.rrd", "--to", "nan"), ("--to",)),
    Case("video-from-negative", ("video", ".", "--out", "v.mp4", "--from", "-3"), ("--from",)),
    # -- handoff
    Case("handoff-seed-negative", ("handoff", "--seed", "-1"), ("--seed",)),
    Case("handoff-no-seed", ("handoff",), ("--seed",)),
    Case("handoff-video-suffix", ("handoff", "--seed", "0", "--video", "v.avi"), ("--video", ".mp4")),
    Case("handoff-video-dir", ("handoff", "--seed", "0", "--video", "x.mp4"), ("--video", "x.mp4")),
    Case("handoff-video-proc", ("handoff", "--seed", "0", "--video", "/proc/x.mp4"), ("--video",)),
    Case("handoff-fps-zero", ("handoff", "--seed", "0", "--video", "v.mp4", "--fps", "0"), ("--fps",)),
    Case("handoff-slab", ("handoff", "--seed", "0", "--blueprint", "slab.yaml"), ("'size'", "154 mm")),
    # -- sweep
    Case("sweep-baseline-negative", ("sweep", "failures", "--baseline", "-1", "--report-only", "--out", "s"),
         ("--baseline",)),
    Case("sweep-range-huge", ("sweep", "team", "--assembly", "1..100000000", "--report-only", "--out", "s"),
         ("--assembly",)),
    Case("sweep-trials-huge", ("sweep", "handoff-tolerance", "--trials", "99999999999", "--report-only", "--out", "s"),
         ("--trials",)),
    Case("sweep-out-file", ("sweep", "team", "--report-only", "--out", "afile"), ("--out", "afile")),
    Case("sweep-seed-negative", ("sweep", "failures", "--seed", "-1", "--report-only", "--out", "s"), ("--seed",)),
    Case("sweep-roles-empty", ("sweep", "failures", "--roles", "", "--report-only", "--out", "s"), ("--roles",)),
    Case("sweep-window-huge", ("sweep", "failures", "--window", "1,1e9", "--report-only", "--out", "s"), ("--window",)),
    Case("sweep-values-many", ("sweep", "handoff-tolerance", "--values", *["0.001"] * 101, "--report-only",
                               "--out", "s"), ("--values", "100")),
    Case("sweep-set-max-time", ("sweep", "team", "--set", "trial.max_time=inf", "--report-only", "--out", "s"),
         ("trial.max_time",)),
    # -- reproduce
    Case("reproduce-out-file", ("reproduce", "table1", "--report-only", "--out", "afile"), ("--out", "afile")),
    Case("reproduce-out-proc", ("reproduce", "table1", "--report-only", "--out", "/proc/x"), ("--out",)),
    Case("reproduce-trials-huge", ("reproduce", "table1", "--trials", "99999999999999", "--report-only", "--out", "r"),
         ("--trials",)),
    Case("reproduce-jobs-huge", ("reproduce", "table1", "--jobs", "100000", "--out", "r"), ("--jobs",)),
    # -- demo
    Case("demo-out-file", ("demo", "--out", "afile"), ("--out", "afile")),
    Case("demo-seed-negative", ("demo", "--seed", "-1", "--out", "d"), ("--seed",)),
    # -- view
    Case("view-robots-huge", ("view", SQUARE, "--robots", "100000"), ("--robots",)),
    # -- generate: the bounds of the other commands, a name that can be a blueprint's, the --out named
    Case("generate-seed-negative", ("generate", "cabin", "--seed", "-1", "--out", "g.yaml"), ("--seed",)),
    Case("generate-seed-huge", ("generate", "cabin", "--seed", "9" * 20, "--out", "g.yaml"), ("--seed", "4294967295")),
    Case("generate-offset-nan", ("generate", "cabin", "--seed", "0", "--offset", "nan,0", "--out", "g.yaml"),
         ("--offset",)),
    Case("generate-yaw-nan", ("generate", "cabin", "--seed", "0", "--yaw", "nan", "--out", "g.yaml"), ("--yaw",)),
    Case("generate-yaw-inf", ("generate", "cabin", "--seed", "0", "--yaw", "inf", "--out", "g.yaml"), ("--yaw",)),
    Case("generate-name-newline", ("generate", "cabin", "--seed", "0", "--name", "a\nb", "--out", "g.yaml"),
         ("--name", "printable")),
    Case("generate-out-dir", ("generate", "cabin", "--seed", "0", "--out", "adir.yaml"), ("--out", "'adir.yaml'", "folder")),
    Case("generate-out-empty", ("generate", "cabin", "--seed", "0", "--out", ""), ("--out", "empty")),
    # -- sweep blueprints
    Case("sweep-blueprints-count-huge", ("sweep", "blueprints", "--count", "100000", "--report-only", "--out", "s"),
         ("--count", "1000")),
    Case("sweep-blueprints-count-zero", ("sweep", "blueprints", "--count", "0", "--report-only", "--out", "s"),
         ("--count",)),
    *(Case(f"sweep-blueprints-max-time-{v}", ("sweep", "blueprints", "--max-time", v, "--report-only", "--out", "s"),
           ("--max-time",)) for v in ("-5", "0", "1e9", "nan")),
    Case("sweep-blueprints-seed-huge", ("sweep", "blueprints", "--seed", "9" * 12, "--report-only", "--out", "s"),
         ("--seed",)),
    Case("sweep-blueprints-out-file", ("sweep", "blueprints", "--report-only", "--out", "afile"), ("--out", "afile")),
    # -- an empty path is refused, never read as the current folder
    Case("run-out-empty", ("run", SQUARE, "--out", ""), ("--out", "empty")),
    Case("run-blueprint-empty", ("run", "", "--out", "r"), ("blueprint", "empty")),
    Case("sweep-out-empty", ("sweep", "team", "--report-only", "--out", ""), ("--out", "empty")),
    Case("sweep-blueprints-out-empty", ("sweep", "blueprints", "--report-only", "--out", ""), ("--out", "empty")),
    Case("reproduce-out-empty", ("reproduce", "table1", "--report-only", "--out", ""), ("--out", "empty")),
    Case("demo-out-empty", ("demo", "--out", ""), ("--out", "empty")),
    Case("figure2-out-empty", ("figure2", "--runs", "1", "--out", ""), ("--out", "empty")),
    Case("render-out-empty", ("render", SQUARE, "--out", ""), ("--out", "empty")),
    Case("video-log-empty", ("video", "", "--out", "v.mp4"), ("DIR", "empty")),
    Case("video-out-empty", ("video", "vd", "--out", ""), ("--out", "empty")),
    Case("rerun-log-empty", ("export-rerun", "", "--out", "t.rrd"), ("DIR", "empty")),
    Case("handoff-video-empty", ("handoff", "--seed", "0", "--video", ""), ("--video", "empty")),
    Case("view-empty", ("view", ""), ("empty",)),
    Case("validate-empty", ("validate", ""), ("BLUEPRINT", "empty")),
    Case("handoff-blueprint-empty", ("handoff", "--seed", "0", "--blueprint", ""), ("--blueprint", "empty")),
    Case("figure2-blueprint-empty", ("figure2", "--runs", "1", "--blueprint", "", "--out", "f2"), ("--blueprint", "empty")),
    Case("sweep-blueprint-empty", ("sweep", "team", "--blueprint", "", "--report-only", "--out", "s"),
         ("--blueprint", "empty")),
]


def youbotsim_cli(*argv: str, env: dict[str, str] | None = None, **kw) -> subprocess.CompletedProcess[str]:  # noqa: ANN003
    """``python -m youbotsim ARGV`` in the current folder; fails the test on a hang."""
    full_env = {**os.environ, "PYTHONPATH": SRC, "MUJOCO_GL": "egl", **(env or {})}
    try:
        return subprocess.run([sys.executable, "-m", "youbotsim", *argv], capture_output=True,
                              text=True, timeout=TIMEOUT, env=full_env, **kw)
    except subprocess.TimeoutExpired:
        pytest.fail(f"youbotsim {' '.join(argv)[:200]} did not answer within {TIMEOUT:.0f} s")


def assert_refused(proc: subprocess.CompletedProcess[str], *needles: str) -> str:
    """Exit code 2, one stderr line without a traceback, holding every needle; returns the line."""
    lines = proc.stderr.splitlines()
    assert "Traceback" not in proc.stderr, proc.stderr[-2000:]
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert len(lines) == 1, proc.stderr[-2000:]
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert len(lines[0]) < 600, lines[0][:700]
    return lines[0]


@pytest.fixture
def bad_files(tmp_path: Path) -> Path:
    """The test's folder (also the working directory) holding :data:`FILES` and friends."""
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "supply-huge.yaml").write_text(CUBES.format(s=0.04, supply=2_000_000, z=0.02))
    with open(tmp_path / "huge.yaml", "wb") as fh:  # sparse: 5 MiB of nothing on disk
        fh.truncate(5 * 1024 * 1024)
    for folder in ("x.png", "x.mp4", "vd/trial.mp4", "adir.yaml"):
        (tmp_path / folder).mkdir(parents=True)
    os.symlink("loop.yaml", tmp_path / "loop.yaml")
    return tmp_path


@pytest.mark.parametrize("case", [pytest.param(c, id=c.id) for c in CASES])
def test_bad_input_is_one_line_and_exit_2(bad_files: Path, case: Case) -> None:
    before = set(os.listdir(bad_files))
    proc = youbotsim_cli(*case.argv, cwd=bad_files)
    assert_refused(proc, *case.needles)
    left = set(os.listdir(bad_files)) - before
    assert not left, f"a refused command left {sorted(left)} behind"


# ------------------------------------------------------------------------------------------
# cases that need more than a command line
# ------------------------------------------------------------------------------------------
def test_an_endless_pipe_is_read_only_up_to_the_bound(tmp_path: Path) -> None:
    script = f"yes | {sys.executable} -m youbotsim validate /dev/stdin"
    proc = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=TIMEOUT,
                          env={**os.environ, "PYTHONPATH": SRC})
    assert_refused(proc, "/dev/stdin", "bytes")


def test_ctrl_c_stops_a_read_from_a_fifo_without_writer(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    # SIGINT at its default in the child: a shell's background job (a CI runner's, `make test &`)
    # starts with it ignored, and Python then installs no KeyboardInterrupt for it
    proc = subprocess.Popen([sys.executable, "-m", "youbotsim", "validate", str(fifo)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env={**os.environ, "PYTHONPATH": SRC},
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(2.0)  # python started and waits for a writer of the FIFO
    proc.send_signal(signal.SIGINT)
    try:
        _, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        proc.kill()
        pytest.fail("Ctrl-C did not stop validate reading a FIFO")
    assert proc.returncode == 130 and "Traceback" not in err and len(err.splitlines()) == 1, err


def test_a_pipe_with_a_blueprint_is_read(tmp_path: Path) -> None:
    text = Path(SQUARE).read_text()
    proc = subprocess.run([sys.executable, "-m", "youbotsim", "validate", "/dev/stdin"], input=text,
                          capture_output=True, text=True, timeout=TIMEOUT, env={**os.environ, "PYTHONPATH": SRC})
    assert proc.returncode == 0 and "4 parts" in proc.stdout, proc.stderr


def test_plain_validate_keeps_the_abstract_airplane_valid(tmp_path: Path) -> None:
    proc = youbotsim_cli("validate", AIRPLANE, cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


@pytest.mark.parametrize("name", ["square", "tower", "stairs"])
def test_physical_validate_accepts_the_shipped_physical_blueprints(tmp_path: Path, name: str) -> None:
    proc = youbotsim_cli("validate", "--physical", str(blueprint_file(name)), cwd=tmp_path)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_handoff_list_params_needs_no_seed(tmp_path: Path) -> None:
    proc = youbotsim_cli("handoff", "--list-params", cwd=tmp_path)
    assert proc.returncode == 0 and "grip_force" in proc.stdout, proc.stderr


def test_view_with_an_unusable_display_is_one_line_and_leaves_no_log(tmp_path: Path) -> None:
    proc = youbotsim_cli("view", SQUARE, cwd=tmp_path, env={"DISPLAY": ":99", "WAYLAND_DISPLAY": ""})
    assert_refused(proc, "display", ":99")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    proc = subprocess.run([sys.executable, "-m", "youbotsim", "view", SQUARE], capture_output=True, text=True,
                          timeout=TIMEOUT, cwd=tmp_path, env={**env, "PYTHONPATH": SRC})
    assert_refused(proc, "no display")


def test_view_names_a_bad_blueprint_before_it_looks_for_a_display(tmp_path: Path) -> None:
    env = {"DISPLAY": ":99", "WAYLAND_DISPLAY": ""}
    assert_refused(youbotsim_cli("view", str(tmp_path / "nosuch.yaml"), cwd=tmp_path, env=env), "nosuch.yaml", "no such file")
    bad = tmp_path / "floating.yaml"
    bad.write_text(Path(SQUARE).read_text().replace("position: [0.0, -0.125, 0.02]", "position: [0.0, -0.125, 0.5]"))
    assert_refused(youbotsim_cli("view", str(bad), cwd=tmp_path, env=env), "floating.yaml", "l0_south")


def test_ray_executor_without_ray_is_one_line(tmp_path: Path) -> None:
    try:
        import ray  # noqa: F401
    except ImportError:
        pass
    else:
        pytest.skip("ray is installed")
    proc = youbotsim_cli("reproduce", "table1", "--trials", "1", "--executor", "ray", "--out", "r", cwd=tmp_path)
    assert_refused(proc, "ray")


def test_a_fifo_nothing_writes_to_is_refused_after_the_wait(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    from youbotsim.blueprint import load as blueprint_load
    from youbotsim.errors import BlueprintError

    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    monkeypatch.setattr(blueprint_load, "FIFO_WRITER_WAIT", 0.2)
    with pytest.raises(BlueprintError, match="nothing wrote to within 0.2 s"):
        blueprint_load.read_bounded(str(fifo))


@pytest.mark.parametrize("argv, flag", [
    (["validate", "--assembly", "2", SQUARE], "--assembly: applies with --reach only"),
    (["validate", "--robots", "3", SQUARE], "--robots: applies with --physical only"),
    (["render", SQUARE, "--robots", "3", "--assembly", "2", "--delivery", "2", "--out", "x.png"], "make 4"),
])
def test_a_flag_that_would_be_ignored_is_refused(tmp_path: Path, argv: list[str], flag: str) -> None:
    assert_refused(youbotsim_cli(*argv, cwd=tmp_path), flag)


def test_progress_bars_draw_on_a_terminal_that_reports_no_size(monkeypatch) -> None:
    """A pseudo-terminal opened without a size (``script``, CI runners) reports 0 columns and
    0 lines, and tqdm then draws nothing (a new user saw no progress from ``run``): the bars
    get a size of their own there, and follow the terminal's otherwise."""
    import os

    from tqdm import tqdm

    from youbotsim import outputs

    monkeypatch.setattr(os, "get_terminal_size", lambda fd=None: os.terminal_size((0, 0)))
    kw = outputs.bar_width()
    assert kw == {"ncols": outputs.BAR_FALLBACK_SIZE[0], "nrows": outputs.BAR_FALLBACK_SIZE[1]}
    import io

    buf = io.StringIO()
    bar = tqdm(total=10, file=buf, **kw)
    bar.update(3)
    bar.close()
    assert "3/10" in buf.getvalue()
    monkeypatch.setattr(os, "get_terminal_size", lambda fd=None: os.terminal_size((120, 40)))
    assert outputs.bar_width() == {"dynamic_ncols": True}
