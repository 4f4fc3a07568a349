"""Playback of a state log in MuJoCo's viewer (``youbotsim view DIR``): the clock and its keys.

:class:`Player` is the viewer-free part (so it is tested headlessly): simulated time advances
with the wall clock times the speed, and the keys pause, change the speed and jump.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

#: GLFW key codes the player answers to
KEY_SPACE, KEY_EQUAL, KEY_MINUS, KEY_RIGHT, KEY_LEFT, KEY_HOME = 32, 61, 45, 262, 263, 268
#: a jump with the arrow keys [s of simulated time]
JUMP_S = 10.0
#: playback speeds allowed (x real time)
SPEED_MIN, SPEED_MAX = 0.125, 64.0


@dataclass
class Player:
    """The playback clock of a log ``duration`` [s] long (starts at 0, playing at ``speed``)."""

    duration: float
    t: float = 0.0
    speed: float = 1.0
    paused: bool = False

    def advance(self, wall_dt: float) -> float:
        """Move on by ``wall_dt`` wall seconds; stops at the end. Returns the time [s]."""
        if not self.paused:
            self.t = min(self.duration, self.t + self.speed * max(0.0, wall_dt))
        return self.t

    def key(self, keycode: int) -> None:
        """Space: pause / play; ``=`` / ``-``: speed x2 / /2; right / left: +- 10 s; Home: 0."""
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode == KEY_EQUAL:
            self.speed = min(SPEED_MAX, self.speed * 2.0)
        elif keycode == KEY_MINUS:
            self.speed = max(SPEED_MIN, self.speed / 2.0)
        elif keycode == KEY_RIGHT:
            self.t = min(self.duration, self.t + JUMP_S)
        elif keycode == KEY_LEFT:
            self.t = max(0.0, self.t - JUMP_S)
        elif keycode == KEY_HOME:
            self.t = 0.0


def status_text(log: Any, i: int, player: Player) -> tuple[str, str]:
    """(left column, right column) of the viewer's overlay at sample ``i``."""
    meta = log.meta
    state = "paused" if player.paused else f"x{player.speed:g}"
    left = ["time", "parts placed", "playback"] + list(log.robots)
    right = [f"{player.t:.1f} / {log.duration:.1f} s", f"{int(log.placed[i])} / {meta.get('n_parts', '?')}",
             f"{state} (space, = -, arrows, Home)"]
    right += [f"{role}: {log.activity_at(i, r)}" for r, role in enumerate(meta["roles"])]
    return "\n".join(left), "\n".join(right)
