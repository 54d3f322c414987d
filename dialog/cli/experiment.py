"""``ccgdialog simulate`` and ``ccgdialog experiment``: simulated dialogs and the paper's experiments.

::

    ccgdialog simulate --kb-size 17 --agent dual-track --trials 3 --seed 1
    ccgdialog simulate --level language --kb-size 26 --agent baseline-2
    ccgdialog experiment --trials 3000 --kb-sizes 17,26,37 --batches 5 --agents all \\
        --level observation --seed 0 --jobs 2 --out results/observation
    ccgdialog experiment --shapes 20x50,50x200 --trials 1000 --agents dual-track --out results/scale
    ccgdialog experiment learning --from tests/data/learning_commands.tsv --seed 0 --json learning.json
    ccgdialog experiment --trials 300 --kb-sizes 26 --backend ray --ray-address auto --out results/ray
    ccgdialog experiment sweep tau_delta.yaml --out results/sweep --backend ray

Transcripts and tables go to stdout (``--json`` for machines), progress to stderr: a bar per
policy solve ("solving the 4x4 dialog policy", trials done of the total and the bounds) and, for
``experiment``, one for the trials, when stderr is a terminal (``--progress lines`` for logs).
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
from pathlib import Path
from typing import Any

from lexicon import _cli_options as options

#: The runner's ``DEFAULT_SOLVE_ITERATIONS``, written out so that building the parser (``--help``)
#: does not import the runner and with it numpy and the solver (a test checks that the two agree).
DEFAULT_SOLVE_ITERATIONS = 40

__all__ = ["register"]


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--level", choices=("observation", "language"), default="observation",
                   help="observation: answers drawn from the knowledge-track model (as the paper); "
                        "language: answers in words through the parser (default: observation)")
    p.add_argument("--seed", type=options.seed, default=0, help="root seed (default 0)")
    p.add_argument("--profile", choices=("paper", "paper-printed", "tuned", "fitted"), default="tuned",
                   help="what every agent shares: paper = the authors' experiment code (rewards +-40, "
                        "tau_b = 1 - the printed formula, h quadratic in |I|*|R|, their EF count and cycle: "
                        "item and recipient added at once; our solver's policies); paper-printed = the paper's "
                        "Algorithm 1 as printed on its authors' public simulator's model (rewards +-100, the "
                        "printed tau_b); tuned = ours (default); fitted = tuned with the fitted noise")
    p.add_argument("--user-noise", choices=("independent", "per-dialog"), default="independent",
                   help="the observation-level user's draws: independent (default) or per-dialog = the "
                        "authors' experiment code's one random number per dialog until the KB grows "
                        "(a sensitivity option)")
    p.add_argument("--max-turns", type=int, default=None,
                   help="turn cap; reaching it costs the wrong-report penalty (default: the profile's, 50 paper, 30 tuned)")
    p.add_argument("--unknown-share", type=float, default=0.5,
                   help="share of goals with an item or a recipient the robot does not know (default 0.5)")
    p.add_argument("--both-share", type=float, default=0.0,
                   help="of those, the share lacking both the item and the recipient (default 0)")
    p.add_argument("--goal-mix", choices=("single", "paper", "human-study"), default=None,
                   help="a named goal mix instead of the shares: single = half the goals lack one entity; "
                        "paper = the authors' simulator (half known, the rest uniform over the unknown "
                        "states, both unknown included); human-study = 7 x 7 with 2 + 2 unknown")
    p.add_argument("--solve-seconds", type=float, default=10.0,
                   help="solver time per domain shape when no cached policy fits (default 10; with "
                        "--solve-iterations only a cap of 4x, at least 30 minutes)")
    p.add_argument("--solve-iterations", type=int, default=DEFAULT_SOLVE_ITERATIONS, metavar="N",
                   help="search trials per domain shape: a counted solve, so the same command gives the "
                        f"same numbers on any machine (default {DEFAULT_SOLVE_ITERATIONS}; 0: timed by --solve-seconds)")
    p.add_argument("--policy", choices=("auto", "flat", "summary"), default="auto",
                   help="the dialog policy: flat = the point-based solver's on the flat POMDP; summary = the "
                        "summary-space policy over the exact belief of implicit models (either level); auto "
                        "(default): flat up to 100 requests (10x10), summary above")
    p.add_argument("--drop", type=float, default=0.05, help="language level: share of lines that lose a word (default 0.05)")
    p.add_argument("--swap", type=float, default=0.05, help="language level: share of lines with two words swapped (default 0.05)")
    p.add_argument("--mishear", type=float, default=0.0,
                   help="language level: probability that a value comes out as another known one, a yes as a no (default 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    from dialog.pomdp.progress import PROGRESS_STYLES

    p.add_argument("--progress", choices=PROGRESS_STYLES, default="auto",
                   help="progress on stderr: a bar per policy solve (trials done, bounds; for experiment also one "
                        "for the trials), plain lines (for logs) or none; auto (default): bars when stderr is a "
                        "terminal, else $CCGDIALOG_PROGRESS or none")


def register(subparsers: Any) -> None:
    """Add the ``simulate`` and ``experiment`` subcommands."""
    s = subparsers.add_parser(
        "simulate",
        help="play a few dialogs with a simulated user and print the transcripts",
        description="Play dialogs between a simulated user and an agent variant; print every move.",
    )
    s.add_argument("--kb-size", default="17", help="|KB| (n*n + 1) or a shape such as 4x5 (default 17)")
    s.add_argument("--agent", default="dual-track", help="agent variant ('ccgdialog experiment --list-agents' lists them)")
    s.add_argument("--trials", type=options.count, default=1, help="number of dialogs (default 1)")
    s.add_argument("--first", type=options.seed, default=0, help="index of the first trial (default 0)")
    s.add_argument("--policies", default=None, help="directory whose policies/ caches solved policies (default: the workspace)")
    _common(s)
    s.set_defaults(func=_simulate)

    e = subparsers.add_parser(
        "experiment",
        help="run the paper's simulation experiments (Table 3, Fig. 6, Fig. 8)",
        description="Run trials per agent and |KB| size in parallel; write results.json, results.csv, "
                    "summary.md and PNG figures to --out.",
    )
    e.add_argument("--trials", type=options.count, default=3000, help="trials per agent and size (default 3000)")
    e.add_argument("--kb-sizes", default="17,26,37", help="comma-separated |KB| sizes or shapes (default 17,26,37)")
    e.add_argument("--shapes", default=None, metavar="IxP,...",
                   help="comma-separated domain shapes, items x people, e.g. 20x50,50x200 (instead of --kb-sizes); "
                        "shapes above 10x10 requests get the summary policy unless --policy says otherwise")
    e.add_argument("--batches", type=options.count, default=5, help="batches for mean/std (default 5)")
    e.add_argument("--agents", default="all", help="comma-separated agent names or 'all' (default all)")
    e.add_argument("--jobs", type=options.count, default=os.cpu_count() or 1, help="worker processes (default: all cores)")
    e.add_argument("--out", default="experiment-results", help="output directory (default experiment-results)")
    e.add_argument("--policies", default=None, help="directory whose policies/ caches solved policies (default: --out)")
    e.add_argument("--authors-policies", default=None, metavar="DIR",
                   help="run with the paper authors' SARSOP policies instead of ours: DIR holds their generator's "
                        "1NN.pomdp and 1NN.policy files (checked equal to the profile's models; profile paper)")
    _backend_arguments(e)
    e.add_argument("--no-progress", action="store_true", help="no progress on stderr (the same as --progress none)")
    e.add_argument("--list-agents", action="store_true", help="list the agent variants and exit")
    _common(e)
    e.set_defaults(func=_experiment)
    kinds = e.add_subparsers(dest="experiment_kind", metavar="KIND")
    learning = kinds.add_parser(
        "learning",
        help="measure lexicon learning with simulated users or from a file of labelled commands",
        description="Simulated users teach the robot words in dialogs; after N learning dialogs (each "
                    "checkpoint) measure parse accuracy on held-out paraphrases and the agent's dialogs. "
                    "With --from FILE: confirmed dialogs on the file's training half, then exact parses "
                    "of its test half before and after, the learned statements judged against the "
                    "file's labels, and the development set read before and after.",
    )
    _learning_arguments(learning)
    learning.set_defaults(func=_learning)
    sweep = kinds.add_parser(
        "sweep",
        help="run a parameter sweep (a grid or a list of settings) and compare its points",
        description="Run every point of a sweep file (YAML: base, grid, points, reference, metric; see "
                    "docs/experiments.md) as an experiment in OUT/points/NAME/, then write OUT/sweep.csv, "
                    "OUT/sweep.md (the points by the metric; the best and worst against the reference, paired) "
                    "and PNGs (a heat map over two swept parameters, a line plot over one). A point already "
                    "finished in OUT is not run again.",
    )
    sweep.add_argument("spec", type=Path, metavar="SPEC.yaml", help="the sweep file")
    sweep.add_argument("--out", default="sweep-results", help="output directory (default sweep-results)")
    sweep.add_argument("--jobs", type=options.count, default=os.cpu_count() or 1,
                       help="local: worker processes per point; ray: the CPUs of a local Ray (default: all cores)")
    _backend_arguments(sweep)
    from dialog.pomdp.progress import PROGRESS_STYLES

    sweep.add_argument("--progress", choices=PROGRESS_STYLES, default="auto",
                       help="one bar over all the sweep's trials on stderr, plain lines (for logs) or none (default auto)")
    sweep.add_argument("--json", action="store_true", help="print the files written and every point's row as JSON")
    sweep.set_defaults(func=_sweep)


def _backend_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="where the trials run: local = this machine's processes (--jobs); ray = tasks on a Ray "
                        "cluster (pip install 'ccgdialog[ray]'); the records are the same (default local)")
    p.add_argument("--ray-address", default=None, metavar="auto|HOST:PORT",
                   help="with --backend ray: the cluster to join (auto: the one this machine belongs to; "
                        "ray://HOST:PORT: Ray Client); default: a local Ray of --jobs CPUs")


def _need_ray(args: argparse.Namespace, prog: str) -> bool:
    """False (after one line on stderr) when ``--backend ray`` is asked for without Ray installed."""
    if args.backend != "ray":
        if args.ray_address is not None:
            print(f"{prog}: --ray-address is for --backend ray", file=sys.stderr)
            return False
        return True
    from dialog.experiments.cluster import RAY_HINT, ray_available

    if not ray_available():
        print(f"{prog}: {RAY_HINT}", file=sys.stderr)
        return False
    return True


def _sweep(args: argparse.Namespace) -> int:
    """``experiment sweep``: run the points still missing, write the sweep's files, print its table."""
    if not _need_ray(args, "ccgdialog experiment sweep"):
        return 2
    from dialog.experiments.sweep import SweepError, load_sweep, run_sweep, sweep_markdown, write_sweep

    out = Path(args.out)
    try:
        spec = load_sweep(args.spec, out)
    except SweepError as exc:
        print(f"ccgdialog experiment sweep: {exc}", file=sys.stderr)
        return 2
    command = "ccgdialog " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else ""
    try:
        results = run_sweep(spec, out, backend=args.backend, address=args.ray_address, jobs=args.jobs,
                            progress=args.progress, command=command)
    except KeyboardInterrupt:
        print("ccgdialog experiment sweep: interrupted; the finished points are kept, run the same command to go on",
              file=sys.stderr)
        return 130
    paths = write_sweep(spec, results, out, command)
    if args.json:
        from dialog.experiments.sweep import sweep_rows

        rows = [{k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()} for r in sweep_rows(spec, results)]
        print(json.dumps({"files": {k: str(v) for k, v in paths.items()}, "reference": spec.reference, "rows": rows}, indent=1))
    else:
        print(sweep_markdown(spec, results, command), end="")
        print(f"\nwrote {', '.join(str(p) for p in paths.values())}")
    return 0


def _learning_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the simulated users and the agent (default 0)")
    p.add_argument("--checkpoints", default="0,10,50,200", help="N values, comma-separated (default 0,10,50,200)")
    p.add_argument("--held-out", type=int, default=200, help="held-out paraphrases for parse accuracy (default 200)")
    p.add_argument("--eval-dialogs", type=int, default=30,
                   help="held-out agent dialogs per checkpoint (default 30; 0: none); with --from: 0 skips the "
                        "test half's dialogs, any other number runs them all")
    p.add_argument("--dialogs", choices=("agent", "pairs"), default="agent", help="run learning dialogs with the agent, or use ideal pairs")
    p.add_argument("--p-own", type=float, default=0.7, help="probability that a user says a slot in words the robot lacks (0.7)")
    p.add_argument("--solve-iterations", type=int, default=8, help="solver trials for the dialog policy (default 8)")
    p.add_argument("--png", type=Path, default=None, help="write the learning curve here")
    p.add_argument("--keep", type=Path, default=None, metavar="DIR", help="keep the robot's workspace in DIR/robot (to inspect)")
    p.add_argument("--json", nargs="?", const="-", default=None, metavar="FILE",
                   help="write everything as JSON to FILE (alone: print JSON on stdout instead of the table)")
    p.add_argument("--from", dest="from_file", type=Path, default=None, metavar="FILE",
                   help="learn from dialogs on the training half of a file of labelled commands (columns text, "
                        "task, item, recipient, words, kind, half; see tests/data/learning_commands.tsv) and "
                        "measure its test half before and after")
    p.add_argument("--ask-words", action=argparse.BooleanOptionalAction, default=True,
                   help="with --from: let the robot ask what a word it did not know means (default: on)")
    p.add_argument("--agent-policy", choices=("shipped", "report"), default="shipped",
                   help="with --from: the robot's dialog policy: the shipped solved one, as in chat (default), "
                        "or report, which skips the solved policy")
    p.add_argument("--dev", type=Path, default=None, metavar="FILE",
                   help="with --from: the development set read before and after learning (default: "
                        "tests/data/commands.tsv of the source tree, when there)")


def _learning(args: argparse.Namespace) -> int:
    """``experiment learning``: table (or JSON) on stdout, PNG if asked; ``--from FILE``: the file's experiment."""
    from dataclasses import asdict

    if args.from_file is not None:
        return _learning_from_file(args)
    from dialog.experiments.learning import plot, run_experiment, table

    checkpoints = sorted({int(x) for x in str(args.checkpoints).split(",") if x.strip()})
    rows = run_experiment(
        seed=args.seed,
        checkpoints=checkpoints,
        held_out=args.held_out,
        eval_dialogs=args.eval_dialogs,
        dialogs=args.dialogs,
        p_own=args.p_own,
        solve_iterations=args.solve_iterations,
        workspace=args.keep,
    )
    if args.png is not None:
        plot(rows, args.png, f"learning from dialogs (seed {args.seed}, {args.dialogs})")
    data = [asdict(r) for r in rows]
    if args.json == "-":
        print(json.dumps(data))
        return 0
    if args.json is not None:
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(table(rows))
    return 0


def _learning_from_file(args: argparse.Namespace) -> int:
    """``experiment learning --from FILE``: the table on stdout, everything in ``--json FILE``, progress on stderr."""
    from dialog.experiments.learning import DEV_SET, CommandFileError, file_table, run_from_file

    try:
        report = run_from_file(
            args.from_file,
            seed=args.seed,
            ask_words=args.ask_words,
            policy=None if args.agent_policy == "shipped" else args.agent_policy,
            eval_dialogs=args.eval_dialogs > 0,
            dev_set=args.dev if args.dev is not None else DEV_SET,
            workspace=args.keep,
            progress=True,
        )
    except (CommandFileError, OSError) as exc:
        print(f"ccgdialog experiment learning: {exc}", file=sys.stderr)
        return 2
    data = report.to_json()
    data["command"] = "ccgdialog " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else ""
    if args.json == "-":
        print(json.dumps(data, indent=1))
        return 0
    if args.json is not None:
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n", encoding="utf-8")
    print(file_table(report))
    return 0


def _noise(args: argparse.Namespace) -> Any:
    from dialog.experiments.simulate import NoiseModel

    return NoiseModel(drop=args.drop, swap=args.swap, mishear=args.mishear)


def _shapes(text: str) -> tuple[tuple[int, int], ...]:
    """``"20x50,50x200"`` -> ``((20, 50), (50, 200))`` (items x people).

    Raises:
        ValueError: for an entry that is not ``IxP`` with positive numbers.
    """
    import re

    out = []
    for part in (p.strip() for p in text.split(",")):
        if not part:
            continue
        m = re.fullmatch(r"(\d+)x(\d+)", part)
        if not m or int(m.group(1)) < 1 or int(m.group(2)) < 1:
            raise ValueError(f"bad shape {part!r}: expected items x people such as 20x50")
        out.append((int(m.group(1)), int(m.group(2))))
    if not out:
        raise ValueError("no shape given")
    return tuple(out)


def _policy_dir(args: argparse.Namespace, fallback: str) -> str:
    if args.policies:
        return args.policies
    return fallback


def _simulate(args: argparse.Namespace) -> int:
    from dialog.experiments.agents import get_agent
    from dialog.experiments.runner import ExperimentConfig, ModelCache, parse_kb_sizes, run_trial
    from dialog.experiments.metrics import accurate, success
    from grammars import default_workspace

    try:
        (shape,) = parse_kb_sizes(args.kb_size)
        spec = get_agent(args.agent)
        policies = _policy_dir(args, str(default_workspace()))
        config = ExperimentConfig(trials=max(1, args.first + args.trials), sizes=(shape,), batches=1, agents=(spec.name,),
                                  level=args.level, seed=args.seed, profile=args.profile, max_turns=args.max_turns,
                                  unknown_share=args.unknown_share, both_share=args.both_share,
                                  goal_mix=args.goal_mix, solve_seconds=args.solve_seconds,
                                  solve_iterations=args.solve_iterations or None, policy_dir=policies,
                                  noise=_noise(args), policy=args.policy, user_noise=args.user_noise)
    except (ValueError, KeyError) as exc:
        print(f"ccgdialog simulate: {exc}", file=sys.stderr)
        return 2
    from dialog.pomdp.progress import SolveBars

    bars = SolveBars(sys.stderr, args.progress)
    cache = ModelCache(policies, args.solve_seconds, solve_iterations=args.solve_iterations or None, profile=args.profile,
                       both_unknown=config.both_unknown, progress=bars if bars.enabled else None)
    out = []
    try:
        for t in range(args.first, args.first + args.trials):
            lines: list[str] = []
            record = run_trial(config, spec, shape[0], shape[1], t, cache, lines)
            out.append((record, lines))
    finally:
        bars.close()
    if args.json:
        print(json.dumps([{"record": r.to_json(), "success": success(r), "accurate": accurate(r), "transcript": lines}
                          for r, lines in out], indent=1))
        return 0
    for record, lines in out:
        print(f"== trial {record.trial} ({spec.display}, |KB| {record.kb_size}, {args.level} level)")
        for line in lines:
            print(f"  {line}")
        print(f"  success {success(record)}, accurate KB decision {accurate(record)}")
    return 0


def _experiment(args: argparse.Namespace) -> int:
    from dialog.experiments.agents import agent_names, get_agent, resolve_agents
    from dialog.experiments.runner import ExperimentConfig, aggregate, parse_kb_sizes, run_experiment, summary_markdown, write_outputs

    if args.list_agents:
        for name in agent_names():
            print(f"{name:12s} {get_agent(name).description}")
        return 0
    if not _need_ray(args, "ccgdialog experiment"):
        return 2
    try:
        sizes = _shapes(args.shapes) if args.shapes else parse_kb_sizes(args.kb_sizes)
        agents = tuple(a.name for a in resolve_agents(args.agents))
        config = ExperimentConfig(trials=args.trials, sizes=sizes, batches=args.batches, agents=agents, level=args.level,
                                  seed=args.seed, profile=args.profile, max_turns=args.max_turns,
                                  unknown_share=args.unknown_share, both_share=args.both_share,
                                  goal_mix=args.goal_mix, solve_seconds=args.solve_seconds, solve_iterations=args.solve_iterations or None,
                                  policy_dir=_policy_dir(args, args.out),
                                  noise=_noise(args), policy=args.policy, user_noise=args.user_noise,
                                  authors_policies=args.authors_policies, backend=args.backend,
                                  ray_address=args.ray_address)
    except (ValueError, KeyError) as exc:
        print(f"ccgdialog experiment: {exc}", file=sys.stderr)
        return 2
    command = "ccgdialog " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if sys.argv[1:2] == ["experiment"] else ""
    from dialog.experiments.authors_policies import AuthorsPolicyError

    try:
        result = run_experiment(config, jobs=args.jobs, progress="none" if args.no_progress else args.progress)
    except AuthorsPolicyError as exc:
        print(f"ccgdialog experiment: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("ccgdialog experiment: interrupted (the cluster's tasks were cancelled); the policies solved are kept",
              file=sys.stderr)
        return 130
    paths = write_outputs(result, args.out, command)
    if args.json:
        agg = aggregate(result.records)
        print(json.dumps({
            "seconds": result.seconds,
            "files": {k: str(v) for k, v in paths.items()},
            "summary": {f"{s}/{a}": {m: [None if x != x else x for x in v] for m, v in ms.items()} for (s, a), ms in agg.items()},
        }, indent=1))
    else:
        print(summary_markdown(result, command), end="")
        print(f"\nwrote {', '.join(str(p) for p in paths.values())}")
    return 0
