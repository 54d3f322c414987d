"""SARSOP .policy files: reading SARSOP's own layout, round trips and the error table."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from dialog.errors import PolicyFileError
from dialog.model import build_dialog_model, synthetic_requests
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.policyfile import dumps_policy, loads_policy, read_policy, write_policy

SARSOP_STYLE = """<?xml version="1.0" encoding="ISO-8859-1"?>
<Policy version="0.1" type="value" model="tiger.pomdp" xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="policyx.xsd">
<AlphaVector vectorLength="2" numObsValue="1" numVectors="3">
<Vector action="0" obsValue="0">-81.5975 3.01448 </Vector>
<Vector action="1" obsValue="0">19.3711 -101.0 </Vector>
<SparseVector action="2" obsValue="0"><Entry>1 7.5</Entry></SparseVector>
</AlphaVector> </Policy>
"""


def test_reads_sarsop_layout():
    """Dense and sparse vectors, the xsi attributes and SARSOP's closing line are all understood."""
    p = loads_policy(SARSOP_STYLE)
    assert p.vectors.tolist() == [[-81.5975, 3.01448], [19.3711, -101.0], [0.0, 7.5]]
    assert p.actions.tolist() == [0, 1, 2]
    assert p.n_actions == 3


def test_policy_checked_against_model():
    """With a model given, the number of actions comes from it and the vector length must match."""
    m = build_dialog_model(synthetic_requests(2, 2))
    with pytest.raises(PolicyFileError, match="the model has 5 states"):
        loads_policy(SARSOP_STYLE, pomdp=m.pomdp)
    ok = AlphaVectorPolicy(np.ones((1, 5)), np.array([3]), m.pomdp.n_actions)
    assert loads_policy(dumps_policy(ok), pomdp=m.pomdp).n_actions == 10


@settings(max_examples=40, deadline=None)
@given(
    arrays(np.float64, st.tuples(st.integers(1, 6), st.integers(1, 7)), elements=st.floats(-1e6, 1e6, allow_subnormal=False)),
    st.booleans(),
)
def test_round_trip(vectors, sparse):
    """write -> read gives back equal vectors and actions, dense or sparse."""
    actions = np.arange(vectors.shape[0]) % 3
    p = AlphaVectorPolicy(vectors, actions, 3)
    q = loads_policy(dumps_policy(p, "m.pomdp", sparse=sparse), n_actions=3)
    assert np.array_equal(q.vectors, p.vectors) and np.array_equal(q.actions, p.actions)


def test_file_round_trip(tmp_path):
    """write_policy/read_policy through a file, with a model name that needs escaping."""
    p = AlphaVectorPolicy(np.array([[0.0, 0.0, 2.5], [1.0, -2.0, 0.0]]), np.array([1, 0]), 2)
    write_policy(p, tmp_path / "x.policy", model='a "quoted" & <odd> é.pomdp')
    q = read_policy(tmp_path / "x.policy", n_actions=2)
    assert np.array_equal(q.vectors, p.vectors)


ERRORS = [
    # (text, line, fragment)
    ("<Policy><AlphaVector", 1, "not well-formed XML"),
    ("", 1, "not well-formed XML"),
    ("<Values/>", 1, "expected a <Policy> element, found <Values>"),
    ('<Policy type="action"/>', 1, "only value policies"),
    ("<Policy>\n</Policy>", 1, "exactly one <AlphaVector>, found 0"),
    ('<Policy>\n<AlphaVector numVectors="1">\n</AlphaVector></Policy>', 2, "needs the attribute vectorLength"),
    ('<Policy>\n<AlphaVector vectorLength="two">\n</AlphaVector></Policy>', 2, "must be an integer, found 'two'"),
    ('<Policy>\n<AlphaVector vectorLength="2" numObsValue="3">\n</AlphaVector></Policy>', 2, "numObsValue=3"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<Vector action="0">1 2 3</Vector>\n</AlphaVector></Policy>', 3, "holds 3 numbers, expected vectorLength=2"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<Vector action="0">1 x</Vector>\n</AlphaVector></Policy>', 3, "found 'x'"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<Vector>1 2</Vector>\n</AlphaVector></Policy>', 3, "needs the attribute action"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<Vector action="0" obsValue="1">1 2</Vector>\n</AlphaVector></Policy>', 3, "obsValue must be 0"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<SparseVector action="0">\n<Entry>5 1.0</Entry></SparseVector>\n</AlphaVector></Policy>', 4, "index 5 out of range 0..1"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<SparseVector action="0">\n<Entry>1</Entry></SparseVector>\n</AlphaVector></Policy>', 4, "integer index and a value"),
    ('<Policy>\n<AlphaVector vectorLength="2" numVectors="2">\n<Vector action="0">1 2</Vector>\n</AlphaVector></Policy>', 2, "numVectors=2 but the file holds 1"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n</AlphaVector></Policy>', 2, "holds no alpha vector"),
    ('<Policy>\n<AlphaVector vectorLength="2">\n<Row action="0">1 2</Row>\n</AlphaVector></Policy>', 3, "expected <Vector> or <SparseVector>, found <Row>"),
]


@pytest.mark.parametrize(("text", "line", "fragment"), ERRORS)
def test_error_table(text, line, fragment):
    """Each bad policy file is refused with path:line:col and a message saying what is wrong."""
    with pytest.raises(PolicyFileError) as info:
        loads_policy(text, "p.policy")
    assert fragment in info.value.message
    assert info.value.line == line
    assert str(info.value).startswith(f"p.policy:{line}:")


def test_action_out_of_range():
    """An action index the model does not have is refused."""
    with pytest.raises(PolicyFileError, match="action 2 out of range 0..1"):
        loads_policy(SARSOP_STYLE, n_actions=2)
