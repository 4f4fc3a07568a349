"""Changes of the part cache's supply over a run: one event type for both executors.

A :class:`SupplyEvent` says that from some moment on the cache may give out ``count`` parts
of one type (0: the type has run out; ``None``: every part of it still in the cache). The
moment is given by its :class:`SupplyTrigger`:

- ``AT_TIME``: at ``time`` [s] (the abstract simulator takes only these);
- ``FIRST_PLACED``: right after the first part of the type is placed;
- ``AFTER_OUT``: ``time`` [s] after the type last ran out.

The command-line form (``--supply``) is ``TYPE:EVENT[,EVENT...]`` with events ``out@T``,
``out_after_first_placed``, ``return@T``, ``return+S``, ``N@T`` and ``N+S``
(:func:`parse_supply`); Table III's outage is ``red_cube:out_after_first_placed,return+180``.
"""

from __future__ import annotations

import enum
import math
import re
from dataclasses import dataclass
from typing import Collection

from youbotsim.blueprint import Blueprint
from youbotsim.errors import ConfigError


class SupplyTrigger(enum.Enum):
    """When a :class:`SupplyEvent` takes effect."""

    AT_TIME = "time"
    FIRST_PLACED = "first_placed"
    AFTER_OUT = "after_out"


@dataclass(frozen=True)
class SupplyEvent:
    """From its trigger on, the cache may give out ``count`` parts of ``part_type``.

    Attributes:
        time: when [s] (``AT_TIME``), or the delay after the type ran out [s]
            (``AFTER_OUT``); unused by ``FIRST_PLACED`` (0).
        part_type: the part type.
        count: parts the cache may give out from then on (0: out of stock); ``None``: every
            part of the type still in the cache.
        trigger: what sets the event off.
    """

    time: float
    part_type: str
    count: int | None
    trigger: SupplyTrigger = SupplyTrigger.AT_TIME

    def __post_init__(self) -> None:
        src = "SupplyEvent"
        if not isinstance(self.trigger, SupplyTrigger):
            try:
                object.__setattr__(self, "trigger", SupplyTrigger(self.trigger))
            except ValueError:
                known = ", ".join(t.value for t in SupplyTrigger)
                raise ConfigError(src, "trigger", f"must be one of {known}, got {self.trigger!r}") from None
        if not isinstance(self.part_type, str) or not self.part_type:
            raise ConfigError(src, "part_type", f"must be a part type name, got {self.part_type!r}")
        t = self.time
        if isinstance(t, bool) or not isinstance(t, (int, float)) or not math.isfinite(t) or t < 0:
            raise ConfigError(src, "time", f"must be a number of seconds >= 0, got {t!r}")
        c = self.count
        if c is not None and (isinstance(c, bool) or not isinstance(c, int) or c < 0):
            raise ConfigError(src, "count", f"must be an integer >= 0 or None, got {c!r}")
        from youbotsim.limits import SUPPLY_MAX

        if c is not None and c > SUPPLY_MAX:
            raise ConfigError(src, "count", f"must be at most {SUPPLY_MAX} (a part type's supply), got {c!r:.20}")

    @classmethod
    def at(cls, time: float, part_type: str, count: int | None) -> "SupplyEvent":
        """At ``time`` [s] the cache may give out ``count`` parts (0: out, None: all left)."""
        return cls(time, part_type, count)

    @classmethod
    def after_first_placed(cls, part_type: str, count: int | None = 0) -> "SupplyEvent":
        """Right after the first part of ``part_type`` is placed (default: it runs out)."""
        return cls(0.0, part_type, count, SupplyTrigger.FIRST_PLACED)

    @classmethod
    def after_out(cls, delay: float, part_type: str, count: int | None = None) -> "SupplyEvent":
        """``delay`` [s] after ``part_type`` ran out (default: every part left returns)."""
        return cls(delay, part_type, count, SupplyTrigger.AFTER_OUT)

    @property
    def restocks(self) -> bool:
        """Whether the event makes parts available (rather than running the type out)."""
        return self.count != 0

    def describe(self) -> str:
        """The event in the command-line form, e.g. ``red_cube:return+180``."""
        what = "out" if self.count == 0 else ("return" if self.count is None else str(self.count))
        if self.trigger is SupplyTrigger.AT_TIME:
            return f"{self.part_type}:{what}@{self.time:g}"
        if self.trigger is SupplyTrigger.FIRST_PLACED:
            return f"{self.part_type}:{what}_after_first_placed"
        return f"{self.part_type}:{what}+{self.time:g}"


_TIME = r"(\d+(?:\.\d*)?|\.\d+)"


def parse_supply(text: str, blueprint: Blueprint | Collection[str] | None = None) -> list[SupplyEvent]:
    """Parse one ``--supply`` value (see the module doc).

    Args:
        text: ``TYPE:EVENT[,EVENT...]``.
        blueprint: the blueprint (or its part type names) to check ``TYPE`` against.

    Raises:
        ConfigError: bad syntax or an unknown part type.
    """
    src = "--supply"
    head, sep, tail = text.partition(":")
    ptype = head.strip()
    if not sep or not ptype or not tail.strip():
        raise ConfigError(src, text, "expected TYPE:EVENT[,EVENT...], e.g. red_cube:out_after_first_placed,return+180")
    known = blueprint.part_types if isinstance(blueprint, Blueprint) else blueprint
    if known is not None and ptype not in known:
        raise ConfigError(src, ptype, f"is not a part type of the blueprint ({', '.join(known)})")
    events: list[SupplyEvent] = []
    for ev in tail.split(","):
        ev = ev.strip()
        try:
            _parse_event(ev, ptype, events)
        except ValueError:  # a number too long for int()
            raise ConfigError(src, ev[:40], "holds a number too large") from None
        except ConfigError as exc:
            if exc.source == src:
                raise
            raise ConfigError(src, ev, exc.message) from None
    return events


def _parse_event(ev: str, ptype: str, events: list[SupplyEvent]) -> None:
    """One event of a ``--supply`` value, appended to ``events``."""
    src = "--supply"
    if ev == "out_after_first_placed":
        events.append(SupplyEvent.after_first_placed(ptype))
        return
    m = re.fullmatch(rf"(out|return|\d+)@{_TIME}", ev)
    if m:
        what = m.group(1)
        count = 0 if what == "out" else (None if what == "return" else int(what))
        events.append(SupplyEvent.at(float(m.group(2)), ptype, count))
        return
    m = re.fullmatch(rf"(return|\d+)\+{_TIME}", ev)
    if m:
        what = m.group(1)
        events.append(SupplyEvent.after_out(float(m.group(2)), ptype, None if what == "return" else int(what)))
        return
    raise ConfigError(src, ev, "unknown event; use out@T, out_after_first_placed, return@T, return+S or N@T "
                               "(N@T: from T s on, the cache may give out N parts)")
