"""Audit regressions for the POMDP files, models, beliefs and the `ccgdialog pomdp` command."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from dialog.pomdp.belief import update
from dialog.pomdp.cassandra import MAX_CELLS, loads
from dialog.errors import BeliefError, CassandraError, PolicyFileError
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.policyfile import loads_policy


def _run(argv: list[str]) -> int:
    from dialog.cli.pomdp import register

    parser = argparse.ArgumentParser(prog="ccgdialog")
    register(parser.add_subparsers())
    args = parser.parse_args(argv)
    return int(args.func(args))


_PREAMBLE = "discount: 0.9\nvalues: reward\nstates: {s}\nactions: {a}\nobservations: {z}\n"


def test_huge_counts_in_a_pomdp_file_are_refused():
    """A five-line file declaring 10^8 states is a CassandraError, not a MemoryError."""
    text = _PREAMBLE.format(s=10**8, a=1000, z=1000) + "T: * identity\n"
    with pytest.raises(CassandraError, match="too large"):
        loads(text, "big.pomdp")


def test_many_states_alone_are_refused():
    """|S|^2 beyond the limit is refused even with one action and one observation (dense T scratch)."""
    n = int(MAX_CELLS**0.5) + 1
    with pytest.raises(CassandraError, match="too large"):
        loads(_PREAMBLE.format(s=n, a=1, z=1) + "T: * identity\n")


@pytest.mark.parametrize("text", [None, b"discount: 0.9\n"])
def test_loads_needs_text(text):
    """loads() with something that is not text raises CassandraError, not a TypeError from a regex."""
    with pytest.raises(CassandraError, match="str"):
        loads(text)


def test_policy_with_a_huge_vector_length():
    """A .policy declaring vectorLength 10^11 with a sparse vector is refused before allocating it."""
    xml = (
        '<?xml version="1.0"?><Policy><AlphaVector vectorLength="100000000000" numObsValue="1">'
        '<SparseVector action="0" obsValue="0"></SparseVector></AlphaVector></Policy>'
    )
    with pytest.raises(PolicyFileError, match="too large"):
        loads_policy(xml, "p.policy")


def test_loads_policy_needs_text():
    """loads_policy(None) raises PolicyFileError."""
    with pytest.raises(PolicyFileError):
        loads_policy(None)  # type: ignore[arg-type]


def test_too_large_model_is_refused_before_numpy():
    """A dense 300x300 synthetic dialog model (about 5·10^12 observation cells) raises ValueError naming the
    sizes (without ``implicit=False`` such a model is built implicit: tests/test_implicit_model.py)."""
    with pytest.raises(ValueError, match="too large") as info:
        build_dialog_model(synthetic_requests(300, 300), implicit=False)
    assert "|S| 90001" in str(info.value)  # 300 * 300 requests + the terminal state


@pytest.mark.parametrize("bad", [[np.nan, 0, 0, 0, 0], [-0.5, 1.5, 0, 0, 0]])
def test_update_refuses_a_broken_belief(bad):
    """A belief with NaN or a negative entry is a BeliefError saying so (not 'zero likelihood')."""
    m = build_dialog_model(synthetic_requests(2, 2)).pomdp
    with pytest.raises(BeliefError, match="negative or non-finite"):
        update(m, np.array(bad, dtype=float), 0, 0)


def test_update_accepts_a_list():
    """A belief given as a list works like the array: ask-item in a uniform belief over the four
    requests, answer item1 (p = 0.8 right, 0.2 the other item) gives 0.4/0.4/0.1/0.1 on paper."""
    m = build_dialog_model(synthetic_requests(2, 2)).pomdp
    a, z = m.actions.index("ask-item"), m.observations.index("item-item1")
    b = update(m, [0.25, 0.25, 0.25, 0.25, 0.0], a, z)
    assert np.allclose(b, [0.4, 0.4, 0.1, 0.1, 0.0])


@pytest.mark.parametrize(
    ("options", "fragment"),
    [
        (["--time", "nan"], "--time"),
        (["--time", "inf"], "--time"),
        (["--precision", "-1"], "--precision"),
        (["--precision", "nan"], "--precision"),
        (["--seed", "-1"], "--seed"),
    ],
)
def test_solve_refuses_bad_options_before_reading(tmp_path, capsys, options, fragment):
    """`pomdp solve` with a NaN/infinite time, a negative or NaN precision or a negative seed exits 1
    (the model file does not even exist: options are checked first)."""
    assert _run(["pomdp", "solve", str(tmp_path / "none.pomdp"), "-o", str(tmp_path / "x.policy"), *options]) == 1
    assert fragment in capsys.readouterr().err
    assert not (tmp_path / "x.policy").exists()


def test_solve_to_a_directory_fails_before_solving(tmp_path, capsys):
    """`pomdp solve F -o DIR` exits 1 at once, naming the directory."""
    assert _run(["pomdp", "solve", str(tmp_path / "none.pomdp"), "-o", str(tmp_path)]) == 1
    assert f"{tmp_path}: cannot write: Is a directory" in capsys.readouterr().err


@pytest.mark.parametrize(("options", "fragment"), [(["--seed", "-5"], "--seed"), (["--max-steps", "0"], "--max-steps")])
def test_evaluate_refuses_bad_options(tmp_path, capsys, options, fragment):
    """`pomdp evaluate` with a negative seed or --max-steps 0 exits 1 instead of a traceback or a silent 0.0."""
    assert _run(["pomdp", "evaluate", str(tmp_path / "a.pomdp"), str(tmp_path / "a.policy"), *options]) == 1
    assert fragment in capsys.readouterr().err


def test_export_of_a_too_large_domain(tmp_path, capsys):
    """`pomdp export --items 300 --recipients 300` exits 1 with a message, not a numpy MemoryError traceback."""
    out = tmp_path / "big.pomdp"
    assert _run(["pomdp", "export", "--items", "300", "--recipients", "300", "-o", str(out)]) == 1
    assert "too large" in capsys.readouterr().err
    assert not out.exists()


def test_export_with_only_commas_as_tasks_names_delivery(tmp_path, capsys):
    """`--tasks ,` falls back to delivery and says so (it printed an empty task list)."""
    assert _run(["pomdp", "export", "--items", "2", "--recipients", "2", "--tasks", ",", "-o", str(tmp_path / "x.pomdp")]) == 0
    assert "(delivery)" in capsys.readouterr().out


def test_a_policy_that_cannot_be_cached_is_still_returned(tmp_path, caplog):
    """get_or_solve in a workspace whose policies/ cannot be made (a file is in the way) returns the
    solved policy with a warning, instead of raising after the solve and losing it."""
    from dialog.pomdp.cache import get_or_solve
    from dialog.pomdp.policy import AlphaVectorPolicy

    (tmp_path / "policies").write_text("in the way\n")
    m = build_dialog_model(synthetic_requests(2, 2)).pomdp
    solved = AlphaVectorPolicy(np.zeros((1, m.n_states)), np.array([0]), m.n_actions)
    got = get_or_solve(m, tmp_path, solve_fn=lambda p, warm_start=None: solved)
    assert got.policy is solved and not got.from_cache
    assert "not cached" in got.origin
    assert any("could not cache" in r.getMessage() for r in caplog.records)


def test_workspace_dialog_yaml_that_is_a_directory(tmp_path):
    """WORKSPACE/dialog.yaml being a directory is an error naming it, not silently the shipped values."""
    from dialog.errors import ModelParamsError
    from dialog.model import load_params

    (tmp_path / "dialog.yaml").mkdir()
    with pytest.raises(ModelParamsError, match="dialog.yaml: expected a YAML file, found a directory"):
        load_params(workspace=tmp_path)


def test_binary_dialog_yaml(tmp_path):
    """A binary WORKSPACE/dialog.yaml is a ModelParamsError naming the file, not a UnicodeDecodeError."""
    from dialog.errors import ModelParamsError
    from dialog.model import load_params

    (tmp_path / "dialog.yaml").write_bytes(b"\x7fELF\xd0\xff")
    with pytest.raises(ModelParamsError, match=r"dialog.yaml: not UTF-8 text \(byte 0xd0 at line 1, column 5\)"):
        load_params(workspace=tmp_path)


def test_out_of_range_value_names_the_workspace_file(tmp_path):
    """discount 1.5 in WORKSPACE/dialog.yaml: the message names that file."""
    from dialog.errors import ModelParamsError
    from dialog.model import load_params

    path = tmp_path / "dialog.yaml"
    path.write_text("pomdp:\n  discount: 1.5\n")
    with pytest.raises(ModelParamsError, match="discount") as info:
        load_params(workspace=tmp_path)
    assert str(info.value).startswith(f"{path}: ")


def test_negative_start_entry_is_named():
    """start: 1.5 -0.5 sums to 1 but is no distribution: the message names the negative entry 1."""
    text = _PREAMBLE.format(s=2, a=1, z=1) + "start: 1.5 -0.5\nT: * identity\nO: * uniform\n"
    with pytest.raises(CassandraError, match="entry 1 is negative"):
        loads(text)


def test_export_into_a_file_as_directory(tmp_path, capsys):
    """`pomdp export -o FILE/x.pomdp` where FILE is a regular file says FILE is not a directory
    (it said 'File exists'); `-o DIR` says it is a directory."""
    blocker = tmp_path / "f"
    blocker.write_text("x\n")
    assert _run(["pomdp", "export", "--items", "2", "--recipients", "2", "-o", str(blocker / "x.pomdp")]) == 1
    assert f"{blocker} is not a directory" in capsys.readouterr().err
    assert _run(["pomdp", "export", "--items", "2", "--recipients", "2", "-o", str(tmp_path)]) == 1
    assert "Is a directory" in capsys.readouterr().err
