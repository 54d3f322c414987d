"""Regenerate the solved policies shipped for the shipped domain (``grammars/default/policies/``).

A fresh workspace of the shipped domain takes its first dialog policy and knowledge-track
policy from these files instead of solving them (about 9 s), so the first chat prompts at once.
A shipped policy is only used for a model with the same fingerprint, solved with the same
recipe (see ``dialog.pomdp.cache``), so it can never be wrong for a changed domain — but after
a change of the shipped grammar, KB, ``dialog.yaml`` or ``agent.yaml`` (or of the solver) that
changes the models, the files are stale: ``tests/test_shipped_policies.py`` fails until they are
regenerated with this script.

This runs the agent on a fresh temporary workspace with ``shipped=False`` (so it solves exactly
as a user's agent would), takes the policies it solved and writes them, compressed, as
``<fingerprint>.npz``; files of older fingerprints are removed. The dialog policy is a counted
solve (``solve_iterations`` in ``agent.yaml``): the same on every run of one machine (another
CPU or numpy/BLAS build may take the search elsewhere, to a policy of about the same value). The knowledge-track
policy is a short timed solve (``knowledge_solve_seconds``) that Algorithm 1 never acts on.

Usage::

    python benchmarks/ship_policies.py            # solve and write the shipped policies
    python benchmarks/ship_policies.py --check    # exit 1 when they are missing or stale
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
TARGET = ROOT / "grammars" / "default" / "policies"


def solve_shipped(progress: bool = True) -> list[tuple[str, object, object, str, str]]:
    """Solve the shipped domain's policies on a fresh workspace: ``(track, pomdp, policy, recipe, origin)`` each."""
    from dialog.agent import Agent
    from dialog.pomdp.cache import cached_policy
    from dialog.pomdp.progress import SolveBars

    bars = SolveBars(style="auto" if progress else "none")
    with tempfile.TemporaryDirectory(prefix="ship-policies-") as tmp:
        agent = Agent(Path(tmp), params={"transcript": False}, shipped=False, solve_progress=bars)
        bars.close()
        out = []
        tracks = (("dialog", agent.manager.dialog, agent.policy_origin),
                  ("knowledge", agent.manager.knowledge, agent.knowledge_policy_origin))
        for track, model, origin in tracks:
            pomdp = model.pomdp
            policy = cached_policy(pomdp, tmp)
            if policy is None:
                raise SystemExit(f"the {track} policy was not solved ({origin})")
            if "safety cap" in origin:
                raise SystemExit(f"the {track} policy was {origin}: not shipped")
            out.append((track, pomdp, policy, agent.recipes[pomdp.fingerprint()], origin))
        return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only check that the shipped policies are current")
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    from dialog.pomdp.cache import ship_policy, shipped_policy

    solved = solve_shipped(progress=not args.quiet)
    if args.check:
        stale = []
        for track, pomdp, policy, recipe, _ in solved:
            have = shipped_policy(pomdp, TARGET, recipe)  # type: ignore[arg-type]
            if have is None:
                stale.append(f"{track}: no shipped policy for {pomdp.fingerprint()} ({recipe})")  # type: ignore[attr-defined]
            elif recipe.startswith("solve(max_iterations=") and not (
                np.array_equal(have.actions, policy.actions) and np.allclose(have.vectors, policy.vectors, atol=1e-9)  # type: ignore[attr-defined]
            ):
                stale.append(f"{track}: the shipped policy differs from a fresh counted solve")
        for line in stale:
            print(line, file=sys.stderr)
        print("shipped policies are current" if not stale else "shipped policies are stale: run python benchmarks/ship_policies.py")
        return 1 if stale else 0
    keep = set()
    for track, pomdp, policy, recipe, origin in solved:
        path = ship_policy(pomdp, policy, TARGET, recipe)  # type: ignore[arg-type]
        keep.add(path.name)
        print(f"{track}: {path.relative_to(ROOT)} ({path.stat().st_size:,} bytes; {recipe}; {origin})")
    for old in TARGET.glob("*.npz"):
        if old.name not in keep:
            old.unlink()
            print(f"removed {old.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
