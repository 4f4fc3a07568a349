"""An ordering policy of a user's own for the tests: the later a part is listed in its
blueprint, the sooner it is placed (among the parts placeable at the same time)."""


def reverse(view):
    ids = [p.id for p in view.blueprint.parts]
    return {pid: float(i) for i, pid in enumerate(ids)}


def too_few(view):
    return {view.blueprint.parts[0].id: 1.0}


def raises(view):
    raise RuntimeError("my policy has a bug")
