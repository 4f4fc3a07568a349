"""``youbotsim generate KIND --seed S [options] --out FILE.yaml``: write a generated blueprint.

KIND is one of ``cabin``, ``wall``, ``row``, ``pyramid``, ``stairs``, ``mixed``, ``site``
(:mod:`youbotsim.generate`). Every option left out is drawn from the seed; the same seed and
options give the same file. The file validates (``youbotsim validate FILE``).

Examples::

    youbotsim generate cabin --seed 3 --layers 5 --yaw 0.5 --offset 1.5,1.0 --out cabin.yaml
    youbotsim generate pyramid --seed 1 --base 4 --depth 2 --out pyramid.yaml
    youbotsim generate site --seed 7 --structures 3 --kinds cabin,stairs --out site.yaml
"""

from __future__ import annotations

import argparse
import math
import re
import shlex
import sys
from pathlib import Path

from youbotsim.cli.args import bounded_int, help_with_bound
from youbotsim.errors import ConfigError

KIND_NAMES = ("cabin", "wall", "row", "pyramid", "stairs", "mixed", "site")


def _offset(text: str) -> tuple[float, float]:
    try:
        x, y = (float(v) for v in text.split(",")) if len(text) < 100 else (math.nan, math.nan)
    except ValueError:
        x = y = math.nan
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"expected X,Y: two finite numbers in metres, got {text[:40]!r}")
    return (x, y)


def _finite(text: str) -> float:
    try:
        v = float(text) if len(text) < 100 else math.nan
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number, got {text[:40]!r}")
    return v


#: what argparse takes for a negative number rather than a flag: its own pattern (``-2``,
#: ``-.5``) and a negative X,Y pair, so that ``--offset -2,1.5`` is read as the offset
_NEGATIVE_VALUE = re.compile(r"^-\d+$|^-\d*\.\d+$|^-[\d.eE+-]+,[\d.eE+-]+$")


def add_arguments(p: argparse.ArgumentParser) -> None:
    # argparse keeps the pattern on the parser (no public setting); without it, it stops at
    # ``-2,1.5`` with "expected one argument", and ``--offset=-2,1.5`` is the only way in
    p._negative_number_matcher = _NEGATIVE_VALUE  # type: ignore[attr-defined]
    p.add_argument("kind", choices=KIND_NAMES, metavar="KIND", help="one of " + ", ".join(KIND_NAMES))
    p.add_argument("--seed", type=bounded_int("seed"), required=True, metavar="S",
                   help=help_with_bound("seed of every random choice", "seed"))
    p.add_argument("--out", required=True, metavar="FILE", help="blueprint file to write (.yaml)")
    p.add_argument("--name", default=None,
                   help="blueprint name (default KIND-SEED; one line of printable text, at most 200 characters)")
    p.add_argument("--yaw", type=_finite, default=None, metavar="RAD", help="turn the structure [rad] (within 2 pi)")
    p.add_argument("--offset", type=_offset, default=None, metavar="X,Y",
                   help="shift the structure [m], e.g. --offset -2,1.5")
    p.add_argument("--spares", type=int, default=None, metavar="N", help="extra parts per type in the cache (default 1; 0 to 100)")
    g = p.add_argument_group("shape (drawn when left out)")
    g.add_argument("--layers", type=int, default=None, help="cabin, mixed: log-cabin layers (cabin 1 to 8, mixed legs 1 to 6, finials 1 to 7; a layer the arm cannot reach is refused, naming its part)")
    g.add_argument("--single-top", dest="single_top", action="store_true", default=None,
                   help="cabin: one beam on the top layer")
    g.add_argument("--length", type=int, default=None, help="wall, row: columns (1 to 12)")
    g.add_argument("--height", type=int, default=None, help="wall: levels (1 to 5)")
    g.add_argument("--bond", choices=("stacked", "running"), default=None, help="wall: stacked or running bond")
    g.add_argument("--depth", type=int, default=None, help="wall, pyramid: rows deep (1 or 2)")
    g.add_argument("--base", type=int, default=None, help="pyramid: cubes at the bottom (1 to 8)")
    g.add_argument("--steps", type=int, default=None, help="stairs: the tallest column (1 to 6)")
    g.add_argument("--gap", type=float, default=None, metavar="M", help="wall, row, pyramid, stairs: gap in a row [m], 0.001 to 0.5")
    g.add_argument("--variant", choices=("legs", "finials"), default=None, help="mixed: cabin on cube legs or with cube tops")
    g.add_argument("--legs", type=int, default=None, help="mixed legs: cubes per leg (1 to 4)")
    g.add_argument("--structures", type=int, default=None, help="site: how many structures (default 2-3; 1 to 8)")
    g.add_argument("--kinds", default=None, help="site: kinds to draw from, e.g. cabin,stairs")


OPTION_NAMES = ("yaw", "offset", "spares", "layers", "single_top", "length", "height", "bond", "depth", "base", "steps",
                "gap", "variant", "legs", "structures")


def run(args: argparse.Namespace) -> int:
    from youbotsim.blueprint import parse_blueprint
    from youbotsim.generate import generate, to_yaml
    from youbotsim.outputs import check_output_file
    from youbotsim.trial.record import write_text_atomic

    options = {k: getattr(args, k) for k in OPTION_NAMES if getattr(args, k, None) is not None}
    if args.kinds:
        options["kinds"] = tuple(k.strip() for k in args.kinds.split(",") if k.strip())
    out = check_output_file(args.out, "--out")
    if out.suffix not in (".yaml", ".yml"):
        raise ConfigError("--out", str(out), "must end in .yaml or .yml")
    gen = generate(args.kind, args.seed, options, name=args.name)
    argv = sys.argv[1:] if sys.argv[1:2] == ["generate"] else ["generate", args.kind, "--seed", str(args.seed)]
    command = "youbotsim " + " ".join(shlex.quote(a) for a in argv if a != str(args.out) and a != "--out")
    command = "".join(c if c.isprintable() else " " for c in command)  # one comment line, whatever it held
    text = to_yaml(gen, command)
    bp = parse_blueprint(text, source=str(out))  # read back before writing: never a broken file on disk
    write_text_atomic(out, text)
    counts = ", ".join(f"{name} {n}" for name, n in bp.type_counts().items())
    sys.stdout.write(f"{out}: blueprint {bp.name!r}: {len(bp)} parts ({counts}); "
                     f"{len(bp.gp_edges())} G_p edges, {len(bp.gr_edges())} G_r edges\n")
    return 0
