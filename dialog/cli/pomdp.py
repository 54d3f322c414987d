"""``ccgdialog pomdp``: export models to ``.pomdp``, solve ``.pomdp`` files, evaluate policies.

::

    ccgdialog pomdp export --items 4 --recipients 4 -o d44.pomdp
    ccgdialog pomdp export --track knowledge --workspace ROBOT -o k.pomdp
    ccgdialog pomdp solve d44.pomdp --time 10 --precision 0.01 -o d44.policy
    ccgdialog pomdp evaluate d44.pomdp d44.policy --sims 2000 --seed 1

Results go to stdout (``--json`` for one JSON object), progress to stderr (a bar
when stderr is a terminal; ``--progress lines`` for logs, see
:mod:`dialog.pomdp.progress`). A
file that cannot be read gives one line ``path:line:col: message`` on stderr
and exit status 1. ``solve`` sizes the model before it builds anything: one
that would not fit in memory (``CCGDIALOG_SOLVER_MEMORY``, default 80 % of
the free memory) is refused with the numbers, and the bound precomputation
counts inside ``--time`` (a note on stderr says what was cut to fit).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

from dialog.errors import ModelParamsError
from dialog.pomdp.errors import POMDPFileError
from lexicon import _cli_options as options

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add the ``pomdp`` subcommand with ``export``, ``solve`` and ``evaluate``."""
    p = subparsers.add_parser(
        "pomdp",
        help="export, solve and evaluate POMDPs (Cassandra .pomdp, SARSOP .policy)",
        description="Export the dialog or knowledge POMDP, solve .pomdp files and evaluate policies by simulation.",
    )
    sub = p.add_subparsers(dest="pomdp_command", metavar="ACTION")
    p.set_defaults(func=lambda args: _usage(p))

    e = sub.add_parser("export", help="write the dialog or knowledge POMDP as a Cassandra .pomdp file")
    e.add_argument("--track", choices=("dialog", "knowledge"), default="dialog", help="which track's POMDP (default: dialog)")
    src = e.add_mutually_exclusive_group()
    src.add_argument("--workspace", type=Path, default=None,
                     help="build from this workspace's knowledge base and dialog.yaml "
                          "(default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    src.add_argument("--items", type=int, default=None, metavar="N", help="a synthetic domain with N items (needs --recipients)")
    e.add_argument("--recipients", type=int, default=None, metavar="M", help="number of recipients of the synthetic domain")
    e.add_argument("--tasks", default="delivery", help="comma-separated tasks of the synthetic domain (default: delivery)")
    e.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.pomdp", help="the file to write")
    e.add_argument("--json", action="store_true", help="print a JSON summary")
    e.set_defaults(func=_export)

    s = sub.add_parser("solve", help="solve a .pomdp file with the point-based solver; write a SARSOP .policy")
    s.add_argument("file", type=Path, metavar="FILE.pomdp", help="the POMDP to solve (Cassandra format)")
    s.add_argument("--time", type=float, default=10.0, metavar="S", help="time limit in seconds (default 10)")
    s.add_argument("--precision", type=float, default=1e-3, metavar="E", help="stop when upper - lower <= E (default 0.001)")
    s.add_argument("--seed", type=int, default=0, help="seed of the solver's tie-breaking")
    s.add_argument("-o", "--output", type=Path, required=True, metavar="FILE.policy", help="the policy file to write")
    s.add_argument("--prune", choices=("auto", "reachable", "none"), default="auto",
                   help="write only the witnesses of the beliefs of seeded runs, at most 1,500 vectors (reachable; "
                        "see dialog.pomdp.prune), or every vector (none); auto (default): prune a symmetric "
                        "solve's unfolded set of more than 1,500 vectors")
    from dialog.pomdp.progress import PROGRESS_STYLES

    s.add_argument("--progress", choices=PROGRESS_STYLES, default="auto",
                   help="progress on stderr: a bar (trials, seconds of the time limit, bounds), plain lines "
                        "(for logs) or none; auto (default): a bar when stderr is a terminal, else "
                        "$CCGDIALOG_PROGRESS or none")
    s.add_argument("--quiet", action="store_true", help="no progress on stderr (the same as --progress none)")
    s.add_argument("--json", action="store_true", help="print a JSON summary")
    s.set_defaults(func=_solve)

    v = sub.add_parser("evaluate", help="simulate a policy on a .pomdp file")
    v.add_argument("file", type=Path, metavar="FILE.pomdp", help="the POMDP (Cassandra format)")
    v.add_argument("policy", type=Path, metavar="POLICY", help="its policy (SARSOP .policy file)")
    v.add_argument("--sims", type=int, default=2000, metavar="N", help="number of simulated runs (default 2000)")
    v.add_argument("--seed", type=int, default=0, metavar="K", help="seed of the simulation (default 0)")
    v.add_argument("--max-steps", type=int, default=None, help="longest run (default: until rewards are negligible)")
    v.add_argument("--lookahead", action="store_true", help="choose actions by one-step lookahead on the policy's values")
    v.add_argument("--time", type=options.positive_number, default=60.0, metavar="S",
                   help="time limit in seconds (default 60): the runs done by then are reported, with a note")
    v.add_argument("--memory", type=options.byte_size, default=None, metavar="SIZE",
                   help="memory the evaluation may use, e.g. 2G or 512M (default: $CCGDIALOG_SOLVER_MEMORY, else 80%% "
                        "of the free memory): fewer runs at once when needed, a model whose tables do not fit is refused")
    v.add_argument("--progress", choices=PROGRESS_STYLES, default="auto",
                   help="progress on stderr: a bar of the runs, plain lines (for logs) or none; auto (default): a bar "
                        "when stderr is a terminal, else $CCGDIALOG_PROGRESS or none")
    v.add_argument("--quiet", action="store_true", help="no progress on stderr (the same as --progress none)")
    v.add_argument("--json", action="store_true", help="print a JSON summary")
    v.set_defaults(func=_evaluate)


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help(sys.stderr)
    return 2


def _fail(message: str) -> int:
    sys.stderr.write(f"ccgdialog pomdp: {message}\n")
    return 1


def _emit(args: argparse.Namespace, data: dict[str, Any], lines: list[str]) -> None:
    if args.json:
        sys.stdout.write(json.dumps(data, sort_keys=True) + "\n")
    else:
        sys.stdout.write("\n".join(lines) + "\n")


def _output_problem(path: Path) -> str | None:
    """Why ``path`` cannot be written, checked before any work is done (``None``: it looks writable)."""
    if path.is_dir():
        return f"{path}: cannot write: Is a directory"
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                return f"{path}: cannot write: {parent} is not a directory"
            break
    return None


def _read_model(path: Path) -> Any:
    from dialog.pomdp.cassandra import read_pomdp

    return read_pomdp(path)


# --------------------------------------------------------------------------- export


def _export(args: argparse.Namespace) -> int:
    from dialog.pomdp.cassandra import dumps
    from dialog.model import build_dialog_model, build_knowledge_model, load_params, synthetic_requests
    from grammars import atomic_write, default_workspace

    problem = _output_problem(args.output)
    if problem is not None:
        return _fail(problem)
    workspace: Path | None = None
    if args.items is not None or args.recipients is not None:
        if args.items is None or args.recipients is None:
            return _fail("a synthetic domain needs both --items N and --recipients M")
        if args.items < 1 or args.recipients < 1:
            return _fail("--items and --recipients must be at least 1")
        tasks = tuple(t.strip() for t in args.tasks.split(",") if t.strip()) or ("delivery",)
        requests = synthetic_requests(args.items, args.recipients, tasks)
        params = load_params()
        source = f"synthetic {args.items}x{args.recipients} ({', '.join(tasks)})"
    else:
        from kb import KBError, KnowledgeBase

        workspace = args.workspace if args.workspace is not None else default_workspace()
        try:
            requests = KnowledgeBase(workspace).requests()
            params = load_params(workspace=workspace)
        except (KBError, ModelParamsError) as exc:
            return _fail(str(exc))  # all of it: an unsatisfiable program names the constraint on its second line
        source = f"workspace {workspace}"
    build = build_knowledge_model if args.track == "knowledge" else build_dialog_model
    try:
        model = build(requests, params, implicit=False)  # a file holds the dense arrays
    except ValueError as exc:
        return _fail(str(exc))
    from dialog.pomdp.problem import POMDP

    assert isinstance(model.pomdp, POMDP)
    text = dumps(model.pomdp)
    try:
        atomic_write(args.output, text)
    except OSError as exc:
        return _fail(f"{args.output}: cannot write: {exc.strerror or exc}")
    p = model.pomdp
    data = {
        "output": str(args.output),
        "track": args.track,
        "source": source,
        "workspace": None if workspace is None else str(workspace),
        "states": p.n_states,
        "actions": p.n_actions,
        "observations": p.n_observations,
        "lines": text.count("\n"),
        "fingerprint": p.fingerprint(),
    }
    _emit(args, data, [
        f"wrote {args.output}: {args.track} POMDP of {source}",
        f"|S| = {p.n_states}, |A| = {p.n_actions}, |Z| = {p.n_observations}, {data['lines']} lines",
    ])
    return 0


# --------------------------------------------------------------------------- solve


def _solve(args: argparse.Namespace) -> int:
    from dialog.pomdp.policyfile import write_policy

    # Options first: a bad one must not cost a file read (or a whole solve, for -o).
    if not math.isfinite(args.time) or args.time <= 0:
        return _fail(f"--time must be a positive number of seconds, found {args.time}")
    if not math.isfinite(args.precision) or args.precision < 0:
        return _fail(f"--precision must be a non-negative number, found {args.precision}")
    if args.seed < 0:
        return _fail(f"--seed must not be negative, found {args.seed}")
    problem = _output_problem(args.output)
    if problem is not None:
        return _fail(problem)
    try:
        pomdp = _read_model(args.file)
    except POMDPFileError as exc:
        return _fail(exc.headline)
    except OSError as exc:
        return _fail(f"{args.file}: cannot read: {exc.strerror or exc}")
    try:
        from dialog.pomdp.solver import SolverError, solve
    except ImportError as exc:  # pragma: no cover - the solver ships with the package
        return _fail(f"the solver is not available: {exc}")
    from dialog.pomdp.progress import SolveBars

    bars = SolveBars(sys.stderr, "none" if args.quiet else args.progress)
    progress = bars.callback(f"solving {args.file.name}") if bars.enabled else None
    try:
        result = solve(pomdp, time_limit=args.time, precision=args.precision, progress=progress, seed=args.seed)
    except SolverError as exc:
        return _fail(f"{args.file}: {exc}")
    finally:
        bars.close()
    for note in result.notes:  # how the precomputation was cut to fit --time or the memory
        sys.stderr.write(f"ccgdialog pomdp: note: {note}\n")
    from dialog.pomdp.prune import prune_policy

    written = prune_policy(pomdp, result.policy, args.prune, seed=args.seed)
    try:
        write_policy(written, args.output, model=args.file.name)
    except OSError as exc:
        return _fail(f"{args.output}: cannot write: {exc.strerror or exc}")
    data = {
        "file": str(args.file),
        "output": str(args.output),
        "lower": result.lower,
        "upper": result.upper,
        "gap": result.gap,
        "n_vectors": result.n_vectors,
        "written_vectors": int(written.vectors.shape[0]),
        "seconds": result.seconds,
        "iterations": result.iterations,
        "converged": result.converged,
        "notes": list(result.notes),
    }
    _emit(args, data, [
        f"wrote {args.output}" + ("" if written is result.policy else
                                  f": {written.vectors.shape[0]} of {result.n_vectors} vectors (pruned to reachable beliefs)"),
        f"bounds at the start belief: lower {result.lower:.4f}  upper {result.upper:.4f}  gap {result.gap:.4f}",
        f"{result.n_vectors} vectors, {result.iterations} trials, {result.seconds:.2f} s"
        + (" (converged)" if result.converged else ""),
    ])
    return 0


# --------------------------------------------------------------------------- evaluate

#: Runs simulated at once by ``pomdp evaluate`` (fewer when the memory asks for it): small enough that
#: a time limit stops between chunks, large enough for numpy to pay.
_EVALUATION_CHUNK = 256


def _evaluate(args: argparse.Namespace) -> int:
    from dialog.pomdp.policyfile import read_policy

    if args.sims < 2:
        return _fail("--sims must be at least 2 (for an interval)")
    if args.seed < 0:
        return _fail(f"--seed must not be negative, found {args.seed}")
    if args.max_steps is not None and args.max_steps < 1:
        return _fail(f"--max-steps must be at least 1, found {args.max_steps}")
    try:
        pomdp = _read_model(args.file)
        policy = read_policy(args.policy, pomdp=pomdp)
    except POMDPFileError as exc:
        return _fail(exc.headline)
    except OSError as exc:
        return _fail(f"{getattr(exc, 'filename', '') or args.file}: cannot read: {exc.strerror or exc}")
    from dialog.pomdp._bounds import memory_budget
    from dialog.pomdp.evaluate import EvaluationTooLarge, fitting_chunk, simulate
    from dialog.pomdp.progress import EvaluationBar

    try:
        budget = memory_budget(args.memory)
        chunk = fitting_chunk(pomdp, policy, budget, _EVALUATION_CHUNK, args.lookahead)
    except (EvaluationTooLarge, ValueError) as exc:
        return _fail(f"{args.file}: {exc}")
    if chunk < _EVALUATION_CHUNK:
        sys.stderr.write(f"ccgdialog pomdp: note: {chunk} runs at a time to fit the memory (the numbers differ from "
                         f"those of {_EVALUATION_CHUNK} at a time)\n")
    bar = EvaluationBar(f"evaluating {args.policy.name}", sys.stderr, "none" if args.quiet else args.progress)
    began = time.perf_counter()
    try:
        ev = simulate(pomdp, policy, sims=args.sims, seed=args.seed, max_steps=args.max_steps, lookahead=args.lookahead,
                      chunk=chunk, time_limit=args.time, progress=bar)
    except MemoryError:
        return _fail(f"{args.file}: out of memory while evaluating; give a smaller --memory so fewer runs go at once")
    finally:
        bar.close()
    seconds = time.perf_counter() - began
    if ev.stopped:
        done = (f"cut the first {ev.sims} runs after {ev.cut_at} steps" if ev.cut_at is not None
                else f"stopped the evaluation after {ev.sims} of {args.sims} runs")
        sys.stderr.write(f"ccgdialog pomdp: note: the time limit of {args.time:g} s {done} (--time S gives it longer)\n")
    data = {
        "file": str(args.file),
        "policy": str(args.policy),
        "sims": ev.sims,
        "seed": args.seed,
        "mean": ev.mean,
        "low": ev.low,
        "high": ev.high,
        "std": ev.std,
        "mean_turns": ev.mean_turns,
        "success_rate": ev.success_rate,
        "mean_undiscounted": ev.mean_undiscounted,
        "seconds": seconds,
        "requested": args.sims,
        "stopped": ev.stopped or None,
        "cut_at": ev.cut_at,
        "chunk": chunk,
    }
    success = "n/a (no terminal state)" if ev.success_rate is None else f"{ev.success_rate:.3f}"
    _emit(args, data, [
        f"mean discounted reward {ev.mean:.4f}  95% interval [{ev.low:.4f}, {ev.high:.4f}]  ({ev.sims} runs, seed {args.seed})",
        f"mean turns {ev.mean_turns:.2f}  success rate {success}",
    ])
    return 0
