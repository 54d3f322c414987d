"""Symmetry detection on the dialog models and solving with it (bounds stay valid, policy unfolds)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dialog.pomdp.evaluate import simulate
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp.solver import detect_symmetry, solve
from kb import Request


def test_full_product_dialog_model_is_symmetric_in_items_and_recipients() -> None:
    """3 items x 4 recipients: two renamable slots with 3 and 4 values."""
    sym = detect_symmetry(build_dialog_model(synthetic_requests(3, 4)).pomdp)
    assert sym is not None
    assert sym.n_values == (3, 4)


def test_knowledge_model_is_symmetric_with_unknown_kept_apart() -> None:
    """The knowledge track's UNKNOWN values are never renamed, the known ones still are."""
    sym = detect_symmetry(build_knowledge_model(synthetic_requests(3, 3)).pomdp)
    assert sym is not None
    assert sym.n_values == (3, 3)


def test_partial_kb_is_not_symmetric() -> None:
    """Without one combination, renaming items would map a state to a missing one: no symmetry."""
    requests = synthetic_requests(3, 3)[:-1]
    assert detect_symmetry(build_dialog_model(requests).pomdp) is None


def test_other_parameters_per_value_are_not_mistaken_for_symmetry() -> None:
    """A POMDP whose names are not dialog names has no detected symmetry."""
    from test_solver_tiger import tiger

    assert detect_symmetry(tiger()) is None


def test_guidance_requests_without_item_keep_the_symmetry() -> None:
    """Guidance states (item NONE) map among themselves when recipients are renamed."""
    requests = list(synthetic_requests(2, 3)) + [Request("guidance", None, f"person{i}") for i in (1, 2, 3)]
    sym = detect_symmetry(build_dialog_model(requests).pomdp)
    assert sym is not None and sym.n_values == (2, 3)


@pytest.fixture(scope="module")
def small_dialog():
    return build_dialog_model(synthetic_requests(3, 3), {"discount": 0.95}).pomdp


def test_symmetric_and_plain_solves_bracket_the_same_value(small_dialog) -> None:
    """With and without the symmetry the two intervals [lower, upper] overlap (both are valid)."""
    plain = solve(small_dialog, time_limit=4.0, precision=0.05, symmetry=None)
    sym = solve(small_dialog, time_limit=4.0, precision=0.05, symmetry="auto")
    assert plain.lower <= sym.upper + 1e-6
    assert sym.lower <= plain.upper + 1e-6
    assert sym.gap <= plain.gap + 0.05


def test_unfolded_symmetric_policy_earns_its_lower_bound(small_dialog) -> None:
    """The plain vectors unfolded from the canonical policy achieve the reported lower bound."""
    result = solve(small_dialog, time_limit=8.0, precision=0.05)
    assert result.policy.value(small_dialog.start) == pytest.approx(result.lower, abs=1e-9)
    ev = simulate(small_dialog, result.policy, sims=3000, seed=5)
    assert ev.mean >= result.lower - 4 * ev.std / np.sqrt(ev.sims)
    assert ev.success_rate is not None and ev.success_rate > 0.8


def _shared() -> Path | None:
    here = Path(__file__).resolve().parent.parent
    path = here.parent / "shared" / "pomdp" / "Hallway.pomdp"
    return path if path.exists() else None


@pytest.mark.skipif(_shared() is None, reason="the shared benchmark files are not next to the repository")
def test_hallway_lower_bound_after_ten_trials() -> None:
    """Hallway (60 states, no symmetry): ten trials lift the lower bound far above the blind
    policy's 0.05 (the file resets at the goal, so the discounted value exceeds the 0.51 per run)."""
    from dialog.pomdp.cassandra import read_pomdp

    path = _shared()
    assert path is not None
    pomdp = read_pomdp(path)
    result = solve(pomdp, time_limit=60.0, max_iterations=10)
    assert 0.5 < result.lower <= result.upper
