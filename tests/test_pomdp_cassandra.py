"""Cassandra .pomdp files: every syntax form, the shared benchmark files, round trips and errors."""

from __future__ import annotations

import functools

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from dialog.pomdp.cassandra import CassandraError, dumps, loads, read_pomdp, write_pomdp
from dialog.model import build_dialog_model, build_knowledge_model, synthetic_requests
from dialog.pomdp import POMDP

SHARED = Path(__file__).resolve().parents[1].parent / "shared" / "pomdp"
needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason="shared/pomdp benchmark files not beside the repository")

HEAD = """discount: 0.9
values: reward
states: a b c
actions: x y
observations: u v
"""
# The transitions and observations every model below needs unless it overrides them.
BODY = "T: * identity\nO: * uniform\n"


@functools.cache
def shared(name: str) -> POMDP:
    """Each shared benchmark file is read once per test process (POMDP values are immutable)."""
    return read_pomdp(SHARED / f"{name}.pomdp")


def read(text: str):
    return loads(text, "m.pomdp")


def test_counts_give_numbered_names():
    """states/actions/observations given as counts are named '0', '1', ...; numbers refer to them."""
    p = read("discount: 0.5\nvalues: reward\nstates: 2\nactions: 1\nobservations: 1\nT: 0 : 0 : 1 1.0\nT: 0 : 1 : 1 1.0\nO: * uniform\n")
    assert p.states == ("0", "1")
    assert p.transitions[0].toarray().tolist() == [[0.0, 1.0], [0.0, 1.0]]


@pytest.mark.parametrize(
    ("start", "expected"),
    [
        ("", [1 / 3, 1 / 3, 1 / 3]),
        ("start: uniform\n", [1 / 3, 1 / 3, 1 / 3]),
        ("start: 0.5 0.25 0.25\n", [0.5, 0.25, 0.25]),
        ("start: b\n", [0.0, 1.0, 0.0]),
        ("start: 2\n", [0.0, 0.0, 1.0]),
        ("start include: a c\n", [0.5, 0.0, 0.5]),
        ("start exclude: a\n", [0.0, 0.5, 0.5]),
    ],
)
def test_start_forms(start, expected):
    """Every form of the start belief gives the hand-written distribution."""
    assert read(HEAD + start + BODY).start.tolist() == pytest.approx(expected)


def test_transition_forms_and_overrides():
    """Matrix, row, cell and wildcard T entries; later entries override earlier ones."""
    text = HEAD + "T: x uniform\nT: x : a\n0.0 1.0 0.0\nT: x : * : c 0.0\nT: x : b : * 0.0\nT: x : b : a 1.0\n"
    text += "T: y identity\nT: y : c reset\nstart: 0.5 0.5 0.0\nO: * uniform\n"
    with pytest.raises(CassandraError):  # start after an entry is refused
        read(text)
    text = HEAD + "start: 0.5 0.5 0.0\nT: x uniform\nT: x : a\n0.0 1.0 0.0\nT: x : c : c 0.0\nT: x : c : a 0.5\n"
    text += "T: x : c : b 0.5\nT: x : b : * 0.0\nT: x : b : a 1.0\nT: y identity\nT: y : c reset\nO: * uniform\n"
    p = read(text)
    assert p.transitions[0].toarray().tolist() == [[0, 1, 0], [1, 0, 0], [0.5, 0.5, 0]]
    assert p.transitions[1].toarray().tolist() == [[1, 0, 0], [0, 1, 0], [0.5, 0.5, 0]]


def test_one_full_matrix_per_action():
    """Each action's T given as one matrix of numbers and nothing else (how the paper authors'
    generator writes its models): read as given. This once raised a ValueError from comparing the
    matrix with the word "identity"."""
    text = HEAD + "T: x\n0 1 0\n0 0 1\n1 0 0\nT: y\n1 0 0\n0 1 0\n0 0 1\nO: * uniform\n"
    p = read(text)
    assert p.transitions[0].toarray().tolist() == [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
    assert p.transitions[1].toarray().tolist() == [[1, 0, 0], [0, 1, 0], [0, 0, 1]]


def test_observation_forms():
    """O matrix, row (with uniform), cell and wildcard entries."""
    text = HEAD + "T: * identity\nO: x\n1.0 0.0\n0.0 1.0\n0.5 0.5\nO: y : * uniform\nO: y : a : u 0.9\nO: y : a : v 0.1\n"
    p = read(text)
    assert p.observation_probs[0].tolist() == [[1.0, 0.0], [0.0, 1.0], [0.5, 0.5]]
    np.testing.assert_allclose(p.observation_probs[1], [[0.9, 0.1], [0.5, 0.5], [0.5, 0.5]])


def test_reward_expectation_over_next_state_and_observation():
    """R(a, s) = Σ T(s'|s,a) O(o|a,s') R(a,s,s',o): x moves a to b or c (0.5 each); O(u|b)=1, O(u|c)=0.25.

    R: x : a : b : u 8 and R: x : a : c : * 4 give 0.5*1*8 + 0.5*4 = 6; a matrix for b and a row for c are
    checked the same way, and 'values: cost' negates everything.
    """
    common = "T: * identity\nT: x : a\n0.0 0.5 0.5\nO: * : * : u 1.0\nO: * : c\n0.25 0.75\n"
    p = read(HEAD + common + "R: x : a : b : u 8\nR: x : a : c : * 4\n")
    assert p.rewards[0, 0] == pytest.approx(6.0)
    # row over observations for (y, c, c): 0.25*2 + 0.75*10 = 8
    p = read(HEAD + common + "R: y : c : c\n2 10\n")
    assert p.rewards[1, 2] == pytest.approx(8.0)
    # matrix over (s', o) for (x, a): s'=b,o=u -> 3 ; s'=c: 0.25*1 + 0.75*5 = 4 -> 0.5*3 + 0.5*4 = 3.5
    p = read(HEAD + common + "R: x : a\n0 0\n3 7\n1 5\n")
    assert p.rewards[0, 0] == pytest.approx(3.5)
    cost = read(HEAD.replace("reward", "cost") + common + "R: x : * : * : * 2\n")
    assert cost.rewards[0].tolist() == [-2.0, -2.0, -2.0]


def test_comments_anywhere():
    """'#' comments are ignored, also in the middle of a matrix and after tokens."""
    p = read(HEAD + "T: * identity # stay\nO: x # first row next\n1.0 # u\n0.0\n0.0 1.0\n0.5 0.5\nO: y uniform\n")
    assert p.observation_probs[0, 0].tolist() == [1.0, 0.0]


def test_absorbing_zero_reward_state_is_terminal():
    """A state every action keeps with reward 0 is marked terminal; others are not."""
    p = read(HEAD + BODY + "R: * : a : * : * -1\nR: * : b : * : * -1\n")
    assert p.terminal == (2,)


@needs_shared
def test_tiger_values():
    """Tiger: listen keeps the state and hears right with 0.85; opening resets uniformly; rewards -1/-100/+10."""
    p = read_pomdp(SHARED / "Tiger.pomdp")
    assert p.discount == 0.95
    listen, left, right = (p.actions.index(n) for n in ("listen", "open-left", "open-right"))
    assert p.transitions[listen].toarray().tolist() == [[1, 0], [0, 1]]
    assert p.transitions[left].toarray().tolist() == [[0.5, 0.5], [0.5, 0.5]]
    assert p.observation_probs[listen].tolist() == [[0.85, 0.15], [0.15, 0.85]]
    assert p.rewards[:, 0].tolist() == [-1.0, -100.0, 10.0]
    assert p.rewards[:, 1].tolist() == [-1.0, 10.0, -100.0]


@needs_shared
@pytest.mark.parametrize(("name", "sizes"), [("Hallway", (60, 5, 21)), ("Hallway2", (92, 5, 17)), ("TagAvoid", (870, 5, 30))])
def test_shared_benchmarks_read(name, sizes):
    """The classic benchmarks read into valid POMDPs of the published sizes and round-trip."""
    p = shared(name)
    assert (p.n_states, p.n_actions, p.n_observations) == sizes
    q = loads(dumps(p))
    assert q.fingerprint() == p.fingerprint()


@needs_shared
def test_tagavoid_rewards():
    """TagAvoid: moving costs 1; tagging is +10 where the robot is on the opponent and -10 elsewhere."""
    p = shared("TagAvoid")
    assert set(np.unique(p.rewards).tolist()) <= {-10.0, -1.0, 0.0, 10.0}
    assert (p.rewards[p.actions.index("North")] == -1.0).sum() > 800


@pytest.mark.parametrize("knowledge", [False, True])
def test_dialog_model_round_trip(knowledge, tmp_path):
    """A dialog / knowledge model written and read back has equal matrices, names, start and terminal."""
    reqs = synthetic_requests(3, 2, ("delivery", "guidance"))
    p = (build_knowledge_model(reqs) if knowledge else build_dialog_model(reqs)).pomdp
    write_pomdp(p, tmp_path / "m.pomdp")
    q = read_pomdp(tmp_path / "m.pomdp")
    assert (q.states, q.actions, q.observations) == (p.states, p.actions, p.observations)
    for a in range(p.n_actions):
        assert np.array_equal(q.transitions[a].toarray(), p.transitions[a].toarray())
    assert np.array_equal(q.observation_probs, p.observation_probs)
    assert np.array_equal(q.rewards, p.rewards)
    assert np.array_equal(q.start, p.start) and q.terminal == p.terminal and q.discount == p.discount


def test_writer_is_compact():
    """A 10x10 dialog model is written with identity/wildcards in far fewer lines than it has cells."""
    p = build_dialog_model(synthetic_requests(10, 10)).pomdp
    text = dumps(p)
    assert "T: * identity" in text or "identity" in text
    assert "T: * : * : TERMINAL 1.0" in text or ": * : TERMINAL 1.0" in text
    cells = p.n_actions * p.n_states * (p.n_states + p.n_observations)
    assert len(text.splitlines()) < cells / 50


def test_writer_falls_back_to_counts_for_bad_names():
    """Names that are not Cassandra identifiers are written as counts (and read back numbered)."""
    p = read(HEAD + BODY)
    odd = POMDP(("1st", "b", "c"), p.actions, p.observations, p.transitions, p.observation_probs, p.rewards, p.discount, p.start)
    text = dumps(odd)
    assert "states: 3" in text
    assert read(text).states == ("0", "1", "2")


ERRORS = [
    # (text, line, column, message fragment)
    ("", 0, 0, "empty file"),
    (HEAD.replace("discount: 0.9\n", "") + BODY, 1, 1, "missing 'discount:'"),
    (HEAD + "T: z identity\n", 6, 4, "unknown action 'z'"),
    (HEAD + "T: x : a : d 1.0\n", 6, 12, "unknown state 'd'"),
    (HEAD + "T: x : 7 : a 1.0\n", 6, 8, "state number 7 out of range 0..2"),
    (HEAD + "T: x : a : b one\n", 6, 14, "expected a number for a transition probability, found 'one'"),
    (HEAD + "T: x : a : b 1.5\n", 6, 14, "must be in [0, 1]"),
    (HEAD + "T: x : a\n0.5 0.5\n", 7, 8, "found only 2 before the end of file"),
    (HEAD + "T: x : a\n0.5 0.5 zero\n", 7, 9, "expected 3 numbers for a T row (found 2 before it), found 'zero'"),
    (HEAD + "O: x identity\n", 6, 6, "'identity' needs a square O matrix"),
    (HEAD + BODY + "Q: x\n", 8, 1, "expected 'T:', 'O:', 'R:', 'start' or a preamble line, found 'Q'"),
    (HEAD + "T: * : a : a 0.5\nO: * uniform\n", 6, 1, "T(x, a, *) sums to 0.5, expected 1"),
    (HEAD + "T: * identity\nO: x : b : u 1.0\n", 7, 1, "O(x, a, *) sums to 0, expected 1"),
    (HEAD + BODY + "discount: 0.5\n", 8, 1, "'discount' must come before the T, O and R entries"),
    ("discount: 1.5\n", 1, 11, "the discount must be in (0, 1]"),
    ("values: money\n", 1, 9, "expected 'reward' or 'cost', found 'money'"),
    ("discount: 0.9\nstates: a a\n", 2, 11, "duplicate name 'a' in the states list"),
    ("discount: 0.9\nT: x identity\n", 2, 1, "'states:' must be given before this line"),
    (HEAD + "start: 0.5 0.1 0.1\n", 6, 1, "the start belief must be a distribution"),
    (HEAD + "start exclude: a b c\n", 6, 1, "leaves no state"),
]


@pytest.mark.parametrize(("text", "line", "col", "fragment"), ERRORS)
def test_error_table(text, line, col, fragment):
    """Each bad file is refused with path:line:col and a message saying what was expected."""
    with pytest.raises(CassandraError) as info:
        read(text)
    err = info.value
    assert fragment in err.message
    assert (err.line, err.column) == (line, col)
    expected_head = f"m.pomdp:{line}:{col}: " if line else "m.pomdp: "
    assert str(err).startswith(expected_head)
    assert isinstance(err, ValueError)


def test_error_shows_source_line_and_caret():
    """The rendered error repeats the offending line with a caret under the column."""
    with pytest.raises(CassandraError) as info:
        read(HEAD + "T: x : a : d 1.0\n")
    lines = str(info.value).splitlines()
    assert lines[1].strip() == "T: x : a : d 1.0"
    assert lines[2].index("^") - lines[1].index("T") == 11


@st.composite
def _pomdps(draw):
    """Small random POMDPs with repeated rows, identities, one-hot and uniform rows, so every writer path runs."""
    n_s, n_a, n_z = draw(st.integers(1, 4)), draw(st.integers(1, 3)), draw(st.integers(1, 3))

    def row(n):
        kind = draw(st.sampled_from(["onehot", "uniform", "random"]))
        if kind == "onehot":
            r = np.zeros(n)
            r[draw(st.integers(0, n - 1))] = 1.0
            return r
        if kind == "uniform":
            return np.full(n, 1.0 / n)
        w = np.array(draw(st.lists(st.integers(0, 5), min_size=n, max_size=n)), dtype=float)
        w[draw(st.integers(0, n - 1))] += 1.0
        return w / w.sum()

    def matrix(rows, cols, square):
        if square and draw(st.booleans()):
            return np.eye(rows)
        shared = row(cols)
        return np.array([shared if draw(st.booleans()) else row(cols) for _ in range(rows)])

    ts = [matrix(n_s, n_s, True) for _ in range(n_a)]
    if n_a > 1 and draw(st.booleans()):
        ts[-1] = ts[0]
    obs = np.stack([matrix(n_s, n_z, n_s == n_z) for _ in range(n_a)])
    values = st.sampled_from([0.0, -1.0, 2.5, 30.0, -0.1, 1e-7])
    rewards = np.array(draw(st.lists(values, min_size=n_a * n_s, max_size=n_a * n_s))).reshape(n_a, n_s)
    start = row(n_s)
    names = st.sampled_from(["a", "b-1", "c_2", "D", "e-f-g", "x9"])
    state_names = draw(st.lists(names, min_size=n_s, max_size=n_s, unique=True))
    return POMDP(
        tuple(state_names),
        tuple(f"act{i}" for i in range(n_a)),
        tuple(f"z{i}" for i in range(n_z)),
        tuple(sp.csr_array(t) for t in ts),
        obs,
        rewards,
        draw(st.sampled_from([0.95, 0.99, 1.0])),
        start,
    )


@settings(max_examples=80, deadline=None)
@given(_pomdps())
def test_random_round_trip(p):
    """dumps -> loads gives back the same names and bit-equal T, O, R, start and discount."""
    q = loads(dumps(p))
    assert (q.states, q.actions, q.observations, q.discount) == (p.states, p.actions, p.observations, p.discount)
    for a in range(p.n_actions):
        assert np.array_equal(q.transitions[a].toarray(), p.transitions[a].toarray())
    assert np.array_equal(q.observation_probs, p.observation_probs)
    assert np.array_equal(q.rewards, p.rewards)
    assert np.array_equal(q.start, p.start)


def test_crlf_bom_and_latin1_comments(tmp_path):
    """Windows line ends, a UTF-8 byte-order mark and Latin-1 bytes in comments do not matter."""
    text = "\ufeff" + (HEAD + BODY).replace("\n", "\r\n")
    (tmp_path / "a.pomdp").write_bytes(text.encode("utf-8"))
    assert read_pomdp(tmp_path / "a.pomdp").n_states == 3
    (tmp_path / "b.pomdp").write_bytes(("# caf\xe9\n" + HEAD + BODY).encode("latin-1"))
    assert read_pomdp(tmp_path / "b.pomdp").n_states == 3
