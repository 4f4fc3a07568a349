"""The package's exceptions. All derive from :class:`YoubotsimError`.

The CLI turns any :class:`YoubotsimError` into one line on stderr and exit code 2, so messages
must be complete sentences that name the file, the object and the field at fault.
"""

from __future__ import annotations


class YoubotsimError(Exception):
    """Base class of every error this package raises on purpose."""


class BlueprintError(YoubotsimError):
    """A blueprint file is malformed or physically inconsistent.

    Args:
        file: path of the blueprint (or ``"<string>"``).
        part: id of the part (or part type) at fault, or ``None`` for file-level problems.
        field: the YAML key at fault, or ``None``.
        message: what is wrong.
        kind: what ``part`` names: ``"part"`` or ``"part type"``.
    """

    def __init__(
        self, file: str, part: str | None, field: str | None, message: str, kind: str = "part"
    ) -> None:
        self.file = str(file)
        self.kind = kind
        self.part = part
        self.field = field
        self.message = message
        where = [self.file]
        if part is not None:
            where.append(f"{kind} {part!r}")
        if field is not None:
            where.append(f"field {field!r}")
        super().__init__(": ".join(where) + ": " + message)


class ConfigError(YoubotsimError):
    """A configuration value, ``--set name=value`` pair or command-line flag is invalid.

    Args:
        source: where the value came from (a file path, ``"--set"``, a flag name).
        key: the parameter name.
        message: what is wrong.
    """

    def __init__(self, source: str, key: str | None, message: str) -> None:
        self.source = source
        self.key = key
        self.message = message
        where = source if key is None else f"{source}: {key!r}"
        super().__init__(f"{where}: {message}")


class PhysicsError(YoubotsimError):
    """The simulation became invalid (NaN state, bad acceleration warning, instability).

    A trial that raises this ends as a recorded failure with ``reason``; it never crashes a
    whole experiment.
    """

    def __init__(self, reason: str, time: float | None = None) -> None:
        self.reason = reason
        self.time = time
        at = "" if time is None else f" at t={time:.3f} s"
        super().__init__(f"physics failure{at}: {reason}")


class PlanningError(YoubotsimError):
    """IK, trajectory generation or path planning found no solution."""
