"""How a handoff ended, judged from the world's ground truth (for metrics and tests; the
skills never call it: they only report what they believe)."""

from __future__ import annotations

from dataclasses import dataclass

from youbotsim.physics.world import World


@dataclass(frozen=True)
class HandoffOutcome:
    """How a handoff ended, from the physics.

    Attributes:
        success: the part is held by the receiver's fingers (both pads in contact), off the
            floor, and not in the giver's fingers.
        reason: why not, or ``None``.
        held_by: robots whose both pads touch the part.
        on_floor: the part touches the floor.
    """

    success: bool
    reason: str | None
    held_by: tuple[str, ...]
    on_floor: bool


def handoff_outcome(world: World, part_name: str, giver: str, receiver: str) -> HandoffOutcome:
    """Judge the handoff of ``part_name`` from ``giver`` to ``receiver`` in ``world`` now."""
    held = tuple(r for r in (giver, receiver) if part_name in world.parts_touching_fingers(r))
    on_floor = world.part_touches_floor(part_name)
    if receiver in held and giver not in held and not on_floor:
        return HandoffOutcome(True, None, held, on_floor)
    if on_floor:
        why = "the part fell" if not held else "the part rests on the floor"
    elif giver in held and receiver in held:
        why = "both robots still hold the part"
    elif giver in held:
        why = "the part stayed with the giver"
    else:
        why = "the part is in neither gripper"
    return HandoffOutcome(False, why, held, on_floor)
