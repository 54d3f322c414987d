"""Dialog policies at office-building scale (issue 15): the flat solver, the summary policy and pomdp-py's POUCT.

Two tables, one run:

1. **The policy alone** on each shape's dialog POMDP (``n_items x n_people`` requests, one task,
   the tuned profile's model): every goal known and uniform, the user's answers drawn from the
   model, the flat belief updated exactly by Bayes' rule (on the implicit model of
   ``dialog.model.ImplicitDialogPOMDP``: no dense arrays at any size), a 30-turn cap costing the
   wrong-report penalty. Trial ``t`` of a shape draws its goal and answers from
   ``SeedSequence(seed, spawn_key=(n_items, n_people, t, k))``, the same for every policy.
   Policies: ``flat`` — the point-based solver's (the experiments' counted solve,
   ``--flat-iterations`` search trials, cached in ``--policies``), only up to
   ``--flat-max-requests`` requests (its model and solve grow with the square of the domain);
   ``summary`` — ``dialog/summary.py``; ``pouct`` — pomdp-py's POUCT on the same model (full
   action set, a random rollout, ``--pouct-seconds`` of planning per turn, a depth of
   ``--pouct-depth``), if ``import pomdp_py`` works. "solve / load s" is the policy's one-time cost
   (a cached flat policy loads; POUCT has none, it plans every turn). "vs flat" is the reward
   ratio against the flat policy on the same trials.
2. **Algorithm 1 at scale**: the dual-track agent of the experiments (``ccgdialog experiment``,
   tuned profile, observation level, half the goals naming an item or a person the robot lacks)
   with the summary policy, through the runner's ``run_trial`` and the one ``DialogManager``:
   success, F1 of the KB update, turns, reward, the mean time of a turn (the manager's decision
   and belief updates; and the whole trial's time per turn, the simulated user and model look-ups
   included), and an augmentation end to end on the manager's side: both models of the grown KB
   built, the summary policy got (``hit``: its size bucket already cached; ``miss``: sampled and
   solved) and bound, and ``manager.augment``.

Usage::

    python benchmarks/bench_scale.py                                   # the docs' table (several minutes)
    python benchmarks/bench_scale.py --shapes 4x4,20x50 --trials 200 --pouct-trials 10 --json
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from dataclasses import asdict

import numpy as np

DEFAULT_SHAPES = "4x4,5x5,6x6,8x8,10x10,20x50,50x200"


def _shape(text: str) -> tuple[int, int]:
    a, b = text.lower().split("x")
    return int(a), int(b)


def _model(n_i: int, n_r: int):
    from dialog.experiments.profiles import get_profile
    from dialog.experiments.simulate import Domain
    from dialog.model import build_dialog_model

    d = Domain.of_size(n_i, n_r)
    return build_dialog_model(d.requests(), get_profile("tuned").model_params(), implicit=True)


# --------------------------------------------------------------------------- pomdp-py's POUCT


def _pouct_chooser(model, seconds: float, depth: int, seed: int):
    """A ``choose(belief)`` that plans each turn with pomdp-py's POUCT on ``model`` (a flat dialog model,
    implicit or dense: states sampled from the flat belief, answers from the model's observation blocks)."""
    import random

    import pomdp_py

    p = model.params
    pomdp = model.pomdp
    rnd = random.Random(seed)
    actions = list(range(pomdp.n_actions))
    n_requests = len(model.requests)
    blocks: dict[int, tuple[list[int], np.ndarray]] = {}  # per action, once: |S| x |Z_a| numbers

    def block(a: int) -> tuple[list[int], np.ndarray]:
        if a not in blocks:
            cols, matrix = pomdp.observation_block(a)
            blocks[a] = ([int(z) for z in cols], matrix)
        return blocks[a]

    class S(pomdp_py.State):
        def __init__(self, s):
            self.s = s

        def __hash__(self):
            return self.s

        def __eq__(self, other):
            return isinstance(other, S) and other.s == self.s

    class A(pomdp_py.Action):
        def __init__(self, a):
            self.a = a

        def __hash__(self):
            return self.a

        def __eq__(self, other):
            return isinstance(other, A) and other.a == self.a

    class Z(pomdp_py.Observation):
        def __init__(self, z):
            self.z = z

        def __hash__(self):
            return self.z

        def __eq__(self, other):
            return isinstance(other, Z) and other.z == self.z

    all_actions = [A(a) for a in actions]
    report_from = pomdp.n_actions - n_requests

    class Transition(pomdp_py.TransitionModel):
        def sample(self, state, action):
            return S(model.terminal) if action.a >= report_from or state.s == model.terminal else state

    class Obs(pomdp_py.ObservationModel):
        def sample(self, next_state, action):
            if next_state.s == model.terminal or action.a >= report_from:
                return Z(model.none)
            cols, matrix = block(action.a)
            return Z(rnd.choices(cols, weights=matrix[next_state.s].tolist())[0])

    class Reward(pomdp_py.RewardModel):
        def sample(self, state, action, next_state):
            if state.s == model.terminal:
                return 0.0
            if action.a >= report_from:
                return p.reward_correct_report if action.a - report_from == state.s else p.reward_wrong_report
            return p.reward_wh if model.action_info[action.a].kind == "ask" else p.reward_confirm

    class Policy(pomdp_py.RolloutPolicy):
        def sample(self, state):
            return rnd.choice(all_actions)

        def get_all_actions(self, state=None, history=None):
            return all_actions

        def rollout(self, state, history=None):
            return rnd.choice(all_actions)

    class Belief(pomdp_py.GenerativeDistribution):
        def __init__(self, belief):
            self.belief = belief

        def random(self):
            return S(rnd.choices(range(n_requests), weights=self.belief[:n_requests].tolist())[0])

        def mpe(self):
            return self.random()

    def choose(belief: np.ndarray) -> int:
        agent = pomdp_py.Agent(Belief(belief), Policy(), Transition(), Obs(), Reward())
        planner = pomdp_py.POUCT(max_depth=depth, planning_time=seconds, discount_factor=p.discount,
                                 exploration_const=abs(p.reward_correct_report - p.reward_wrong_report),
                                 rollout_policy=agent.policy_model)
        return planner.plan(agent).a

    return choose


# --------------------------------------------------------------------------- table 1


def _flat_policy(n_i: int, n_r: int, policies: str, iterations: int):
    from dialog.experiments.runner import ModelCache

    cache = ModelCache(policies, solve_iterations=iterations, profile="tuned")
    began = time.perf_counter()
    _, policy = cache.policy(n_i, n_r)
    return policy, time.perf_counter() - began, cache.solve_log[-1][1]


def policy_rows(shapes, trials: int, seed: int, policies: str, flat_max: int, flat_iterations: int,
                pouct_trials: int, pouct_seconds: float, pouct_depth: int) -> tuple[list[dict], list[str]]:
    from dialog.experiments.scale import evaluate_policy, flat_chooser, summary_chooser
    from dialog.summary import summary_policy

    notes: list[str] = []
    try:
        import pomdp_py  # noqa: F401

        have_pouct = True
    except ImportError as exc:
        have_pouct = False
        notes.append(f"pomdp-py's POUCT skipped: {exc} (pip install pomdp-py)")
    rows = []
    for n_i, n_r in shapes:
        model = _model(n_i, n_r)
        label = f"{n_i}x{n_r}"
        flat_reward = None
        flat_stats = None
        if n_i * n_r <= flat_max:
            sys.stderr.write(f"{label}: flat policy (solve or load)\n")
            policy, seconds, origin = _flat_policy(n_i, n_r, policies, flat_iterations)
            stats = evaluate_policy(model, flat_chooser(model, policy), "flat", trials=trials, seed=seed)
            flat_reward, flat_stats = stats.reward, stats
            rows.append(dict(shape=label, states=model.pomdp.n_states, policy="flat", solve_seconds=seconds, origin=origin,
                             vectors=int(policy.vectors.shape[0]), **_stats(stats)))
        else:
            notes.append(f"{label}: flat solver skipped ({n_i * n_r:,} requests > --flat-max-requests {flat_max}: "
                         f"its dense observation array alone would be {_flat_cells(model):,} cells)")
        sys.stderr.write(f"{label}: summary policy\n")
        began = time.perf_counter()
        summary = summary_policy(model, policies)
        seconds = time.perf_counter() - began
        stats = evaluate_policy(model, summary_chooser(model, summary), "summary", trials=trials, seed=seed)
        row = dict(shape=label, states=model.pomdp.n_states, policy="summary", solve_seconds=seconds, origin="summary",
                   vectors=None, **_stats(stats))
        if flat_reward:
            row["vs_flat"] = stats.reward / flat_reward
            row["paired_diff"], row["paired_ci"] = _paired(stats.rewards, flat_stats.rewards)
        rows.append(row)
        if have_pouct and pouct_trials > 0:
            sys.stderr.write(f"{label}: POUCT ({pouct_trials} trials, {pouct_seconds:g} s a turn)\n")
            stats = evaluate_policy(model, _pouct_chooser(model, pouct_seconds, pouct_depth, seed), "pouct",
                                    trials=pouct_trials, seed=seed)
            row = dict(shape=label, states=model.pomdp.n_states, policy="pouct", solve_seconds=0.0, origin="plans each turn",
                       vectors=None, **_stats(stats))
            if flat_reward:
                row["vs_flat"] = stats.reward / flat_reward
            rows.append(row)
    return rows, notes


def _flat_cells(model) -> int:
    return model.pomdp.n_actions * model.pomdp.n_states * model.pomdp.n_observations


def _paired(a, b) -> tuple[float, float]:
    n = min(len(a), len(b))
    d = np.array(a[:n]) - np.array(b[:n])
    return float(d.mean()), 1.96 * float(d.std(ddof=1)) / math.sqrt(n) if n > 1 else float("nan")


def _stats(stats) -> dict:
    d = asdict(stats)
    d.pop("rewards")
    d.pop("policy")
    return d


# --------------------------------------------------------------------------- table 2


def _timed_manager():
    """A ``DialogManager`` subclass that adds up the time of its decisions and belief updates."""
    from dialog.manager import DialogManager

    class TimedManager(DialogManager):
        spent = 0.0
        turns = 0

        def decide(self):
            began = time.perf_counter()
            try:
                return super().decide()
            finally:
                TimedManager.spent += time.perf_counter() - began
                TimedManager.turns += 1

        def observe(self, *args, **kwargs):
            began = time.perf_counter()
            try:
                return super().observe(*args, **kwargs)
            finally:
                TimedManager.spent += time.perf_counter() - began

    return TimedManager


def augmentation_seconds(n_i: int, n_r: int, seed: int, policies: str, mode: str) -> float:
    """One augmentation end to end on the manager's side at ``n_i x n_r``: a dual-track dialog about an
    unknown person runs to the augmentation, then the grown KB's two models are built, the summary
    policy got and bound (``mode`` ``"hit"``: its bucket cached in ``policies``; ``"miss"``: nothing
    cached, sampled and solved) and ``manager.augment`` maps the beliefs."""
    import dialog.summary as summary
    from dialog.experiments.profiles import get_profile
    from dialog.experiments.runner import ModelCache
    from dialog.experiments.simulate import Domain, Goal, ObservationUser
    from dialog.manager import Augment, DialogManager
    from kb.request import Request

    domain = Domain.of_size(n_i, n_r)
    grown = domain.with_entity("recipient", "nate")
    if mode == "hit":
        ModelCache(policies).models(grown, "summary")  # the grown shape's policy into the caches
    directory = policies if mode == "hit" else tempfile.mkdtemp(prefix="bench-scale-miss-")
    cache = ModelCache(directory)
    dialog, knowledge, policy = cache.models(domain, "summary")
    manager = DialogManager(dialog, knowledge, policy, get_profile("tuned").manager)
    user = ObservationUser(Goal(Request(domain.task, domain.items[0], "nate"), "recipient"), np.random.default_rng(seed))
    for _ in range(100):
        decision = manager.decide()
        if isinstance(decision, Augment):
            break
        manager.observe(user.answer(decision, dialog, knowledge, domain))
    else:
        raise RuntimeError(f"{n_i}x{n_r}: the dialog about an unknown person never asked to add one")
    if mode == "miss":
        summary._MEMORY.clear()  # and the directory is new: the grown shape's policy is sampled and solved
    began = time.perf_counter()
    new_dialog, new_knowledge, new_policy = cache.models(grown, "summary")
    manager.augment("recipient", "nate", new_dialog, new_knowledge, new_policy)
    return time.perf_counter() - began


def agent_rows(shapes, trials: int, seed: int, policies: str) -> list[dict]:
    import dialog.experiments.runner as runner
    from dialog.experiments.metrics import success
    from dialog.experiments.runner import ExperimentConfig, aggregate, run_experiment

    rows = []
    for n_i, n_r in shapes:
        label = f"{n_i}x{n_r}"
        sys.stderr.write(f"{label}: {trials} dual-track trials with the summary policy\n")
        config = ExperimentConfig(trials=trials, sizes=((n_i, n_r),), batches=5, agents=("dual-track",),
                                  policy_dir=policies, policy="summary", seed=seed)
        timed = _timed_manager()
        plain, runner.DialogManager = runner.DialogManager, timed  # type: ignore[misc]
        try:
            result = run_experiment(config, jobs=1, progress=False)
        finally:
            runner.DialogManager = plain  # type: ignore[misc]
        agg = next(iter(aggregate(result.records).values()))
        turns = sum(r.turns + 1 for r in result.records)
        sys.stderr.write(f"{label}: augmentations (policy cached, then not)\n")
        hit = augmentation_seconds(n_i, n_r, seed, policies, "hit")
        miss = augmentation_seconds(n_i, n_r, seed, policies, "miss")
        rows.append(dict(shape=label, kb_size=n_i * n_r + 1, trials=trials, success=agg["success"][0],
                         f1=agg["f1"][0], turns=agg["turns"][0], reward=agg["reward"][0],
                         manager_ms_per_turn=1000.0 * timed.spent / max(timed.turns, 1),
                         trial_ms_per_turn=1000.0 * sum(r.seconds for r in result.records) / max(turns, 1),
                         augment_hit_s=hit, augment_miss_s=miss,
                         success_share=sum(success(r) for r in result.records) / len(result.records)))
    return rows


# --------------------------------------------------------------------------- output


def _fmt(x, digits=2):
    return "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def markdown(rows1, notes, rows2) -> str:
    out = ["| shape | \\|S\\| | policy | solve / load s | vectors | ms / turn | success | turns | reward ± 95% | vs flat | summary − flat (paired) ± 95% |",
           "|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows1:
        paired = f"{r['paired_diff']:+.2f} ± {r['paired_ci']:.2f}" if "paired_diff" in r else "–"
        out.append(f"| {r['shape']} | {r['states']:,} | {r['policy']} | {_fmt(r['solve_seconds'], 1)} ({r['origin']}) | "
                   f"{r['vectors'] if r['vectors'] is not None else '–'} | {_fmt(r['ms_per_turn'], 2)} | {_fmt(r['success'])} | "
                   f"{_fmt(r['turns'])} | {_fmt(r['reward'])} ± {_fmt(r['reward_ci'])} | "
                   f"{_fmt(r.get('vs_flat'), 3)} | {paired} |")
    out += [""] + [f"- {n}" for n in notes]
    if rows2:
        out += ["", "| shape | \\|KB\\| | trials | success | F1 | turns | reward | manager ms / turn | trial ms / turn | "
                "augmentation s, policy cached / solved |",
                "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for r in rows2:
            out.append(f"| {r['shape']} | {r['kb_size']:,} | {r['trials']} | {_fmt(r['success'])} | {_fmt(r['f1'])} | "
                       f"{_fmt(r['turns'])} | {_fmt(r['reward'])} | {_fmt(r['manager_ms_per_turn'], 2)} | "
                       f"{_fmt(r['trial_ms_per_turn'], 2)} | {_fmt(r['augment_hit_s'], 2)} / {_fmt(r['augment_miss_s'], 2)} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shapes", default=DEFAULT_SHAPES, help=f"items x people, comma-separated (default {DEFAULT_SHAPES})")
    ap.add_argument("--trials", type=int, default=1000, help="dialogs per shape and policy for flat and summary (default 1000)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--policies", default=None, help="policy cache directory (default: a fresh temporary one)")
    ap.add_argument("--flat-max-requests", type=int, default=100, help="largest domain the flat solver gets (default 100: 10x10)")
    ap.add_argument("--flat-iterations", type=int, default=40, help="search trials of the flat counted solve (default 40, the experiments')")
    ap.add_argument("--pouct-trials", type=int, default=30, help="dialogs per shape for POUCT (default 30; 0: none)")
    ap.add_argument("--pouct-seconds", type=float, default=0.1, help="POUCT's planning time per turn (default 0.1 s)")
    ap.add_argument("--pouct-depth", type=int, default=10, help="POUCT's tree depth (default 10)")
    ap.add_argument("--agent-shapes", default="20x50,50x200", help="shapes of table 2 (default 20x50,50x200; '' for none)")
    ap.add_argument("--agent-trials", type=int, default=1000, help="dual-track trials per shape in table 2 (default 1000)")
    ap.add_argument("--json", action="store_true", help="print JSON instead of Markdown")
    args = ap.parse_args(argv)
    shapes = [_shape(s) for s in args.shapes.split(",") if s.strip()]
    agent_shapes = [_shape(s) for s in args.agent_shapes.split(",") if s.strip()]
    policies = args.policies or tempfile.mkdtemp(prefix="bench-scale-")
    began = time.perf_counter()
    rows1, notes = policy_rows(shapes, args.trials, args.seed, policies, args.flat_max_requests, args.flat_iterations,
                               args.pouct_trials, args.pouct_seconds, args.pouct_depth)
    rows2 = agent_rows(agent_shapes, args.agent_trials, args.seed, policies) if agent_shapes else []
    notes.append(f"wall time {time.perf_counter() - began:.0f} s")
    if args.json:
        print(json.dumps({"policies": rows1, "notes": notes, "agent": rows2}, indent=1))
    else:
        print(markdown(rows1, notes, rows2), end="")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
