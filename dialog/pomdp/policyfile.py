"""SARSOP ``.policy`` files: the XML alpha-vector format, to and from :class:`dialog.AlphaVectorPolicy`.

The format, as written by SARSOP's ``pomdpsol`` and read by its ``pomdpeval`` and
``pomdpsim``::

    <?xml version="1.0" encoding="ISO-8859-1"?>
    <Policy version="0.1" type="value" model="tiger.pomdp">
    <AlphaVector vectorLength="2" numObsValue="1" numVectors="2">
    <Vector action="0" obsValue="0">-81.59 3.01</Vector>
    <SparseVector action="1" obsValue="0"><Entry>1 7.5</Entry></SparseVector>
    </AlphaVector>
    </Policy>

A ``Vector`` lists all ``vectorLength`` values; a ``SparseVector`` lists
``<Entry>index value</Entry>`` pairs, the others being zero. ``obsValue`` is the
value of SARSOP's fully observed state variable (MOMDP models); a flat POMDP has
``numObsValue="1"`` and ``obsValue="0"`` everywhere, which is all this module
accepts.

>>> import numpy as np
>>> from dialog.pomdp.policy import AlphaVectorPolicy
>>> p = AlphaVectorPolicy(np.array([[1.5, 0.0], [0.0, 2.0]]), np.array([0, 1]), 2)
>>> q = loads_policy(dumps_policy(p))
>>> q.vectors.tolist(), q.actions.tolist()
([[1.5, 0.0], [0.0, 2.0]], [0, 1])
"""

from __future__ import annotations

import os
import warnings
import xml.parsers.expat
from dataclasses import dataclass, field
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np

from dialog.pomdp.errors import PolicyFileError
from dialog.pomdp.policy import AlphaVectorPolicy
from dialog.pomdp.problem import POMDP
from grammars import atomic_write

__all__ = ["PolicyFileError", "dumps_policy", "loads_policy", "read_policy", "write_policy"]


@dataclass(slots=True)
class _Node:
    tag: str
    attrs: dict[str, str]
    line: int
    column: int
    text: list[str] = field(default_factory=list)
    children: list[_Node] = field(default_factory=list)


class _Reader:
    def __init__(self, text: str, path: str) -> None:
        self.text = text
        self.lines = text.splitlines()
        self.path = path

    def error(self, message: str, line: int = 0, column: int = 0) -> PolicyFileError:
        source = self.lines[line - 1] if 0 < line <= len(self.lines) else ""
        return PolicyFileError(message, self.path, line, column, source)

    def tree(self) -> _Node:
        parser = xml.parsers.expat.ParserCreate()
        root: list[_Node] = []
        stack: list[_Node] = []

        def start(tag: str, attrs: dict[str, str]) -> None:
            node = _Node(tag, attrs, parser.CurrentLineNumber, parser.CurrentColumnNumber + 1)
            if stack:
                stack[-1].children.append(node)
            else:
                root.append(node)
            stack.append(node)

        def end(tag: str) -> None:
            stack.pop()

        def chars(data: str) -> None:
            if stack:
                stack[-1].text.append(data)

        parser.StartElementHandler = start
        parser.EndElementHandler = end
        parser.CharacterDataHandler = chars
        try:
            parser.Parse(self.text, True)
        except xml.parsers.expat.ExpatError as exc:
            message = xml.parsers.expat.ErrorString(exc.code)
            raise self.error(f"not well-formed XML: {message}", exc.lineno, exc.offset + 1) from None
        if not root:
            raise self.error("no XML element found", 1, 1)
        return root[0]

    def int_attr(self, node: _Node, name: str, minimum: int = 0) -> int:
        raw = node.attrs.get(name)
        if raw is None:
            raise self.error(f"<{node.tag}> needs the attribute {name}", node.line, node.column)
        try:
            value = int(raw.strip())
        except ValueError:
            raise self.error(f"<{node.tag}> attribute {name} must be an integer, found {raw!r}", node.line, node.column) from None
        if value < minimum:
            raise self.error(f"<{node.tag}> attribute {name} must be at least {minimum}, found {value}", node.line, node.column)
        return value

    def numbers(self, node: _Node, what: str) -> np.ndarray:
        raw = "".join(node.text).split()
        try:
            values = np.array(raw, dtype=np.float64)
        except ValueError:
            bad = next(t for t in raw if not _is_float(t))
            raise self.error(f"<{node.tag}> holds {what}, found {bad!r}", node.line, node.column) from None
        if not np.all(np.isfinite(values)):
            raise self.error(f"<{node.tag}> holds a value that is not finite", node.line, node.column)
        return values

    def dense(self, node: _Node, length: int) -> np.ndarray:
        text = "".join(node.text)
        try:
            with warnings.catch_warnings():
                # numpy warns when it cannot read the text to its end (a bad token): take the slow path
                warnings.simplefilter("error")
                values = np.fromstring(text, dtype=np.float64, sep=" ")  # C speed
        except (DeprecationWarning, ValueError):
            values = np.zeros(0)
        if values.size != length or not np.all(np.isfinite(values)):
            values = self.numbers(node, f"{length} numbers")  # the slow path finds the bad token
            if values.size != length:
                raise self.error(f"<Vector> holds {values.size} numbers, expected vectorLength={length}", node.line, node.column)
        return values

    def policy(self, n_states: int | None, n_actions: int | None) -> AlphaVectorPolicy:
        root = self.tree()
        if root.tag != "Policy":
            raise self.error(f"expected a <Policy> element, found <{root.tag}>", root.line, root.column)
        kind = root.attrs.get("type", "value")
        if kind != "value":
            raise self.error(f"only value policies (type=\"value\") can be read, found type={kind!r}", root.line, root.column)
        blocks = [c for c in root.children if c.tag == "AlphaVector"]
        if len(blocks) != 1:
            raise self.error(f"<Policy> must hold exactly one <AlphaVector>, found {len(blocks)}", root.line, root.column)
        block = blocks[0]
        length = self.int_attr(block, "vectorLength", 1)
        if length > _MAX_LENGTH:  # every vector is held densely
            raise self.error(f"vectorLength={length} is too large; at most {_MAX_LENGTH:,} states are read", block.line, block.column)
        if n_states is not None and length != n_states:
            raise self.error(
                f"the policy's vectors have length {length}, the model has {n_states} states", block.line, block.column
            )
        n_obs_value = self.int_attr(block, "numObsValue", 1) if "numObsValue" in block.attrs else 1
        if n_obs_value != 1:
            raise self.error(
                f"numObsValue={n_obs_value}: policies of factored (MOMDP) models are not supported, expected 1",
                block.line,
                block.column,
            )
        vectors: list[np.ndarray] = []
        actions: list[int] = []
        for node in block.children:
            if node.tag not in ("Vector", "SparseVector"):
                raise self.error(f"expected <Vector> or <SparseVector>, found <{node.tag}>", node.line, node.column)
            action = self.int_attr(node, "action")
            if n_actions is not None and action >= n_actions:
                raise self.error(f"action {action} out of range 0..{n_actions - 1}", node.line, node.column)
            if "obsValue" in node.attrs and self.int_attr(node, "obsValue") != 0:
                raise self.error(f"obsValue must be 0 for a flat POMDP, found {node.attrs['obsValue']!r}", node.line, node.column)
            if node.tag == "Vector":
                values = self.dense(node, length)
            else:
                values = np.zeros(length)
                for entry in node.children:
                    if entry.tag != "Entry":
                        raise self.error(f"expected <Entry> in <SparseVector>, found <{entry.tag}>", entry.line, entry.column)
                    pair = self.numbers(entry, "an index and a value")
                    if pair.size != 2 or pair[0] != int(pair[0]):
                        raise self.error("<Entry> must hold an integer index and a value", entry.line, entry.column)
                    idx = int(pair[0])
                    if not 0 <= idx < length:
                        raise self.error(f"<Entry> index {idx} out of range 0..{length - 1}", entry.line, entry.column)
                    values[idx] = pair[1]
            vectors.append(values)
            actions.append(action)
        declared = block.attrs.get("numVectors")
        if declared is not None and self.int_attr(block, "numVectors") != len(vectors):
            raise self.error(f"numVectors={declared} but the file holds {len(vectors)} vectors", block.line, block.column)
        if not vectors:
            raise self.error("the policy holds no alpha vector", block.line, block.column)
        count = n_actions if n_actions is not None else max(actions) + 1
        return AlphaVectorPolicy(np.vstack(vectors), np.array(actions, dtype=np.int64), count)


_MAX_LENGTH = 2**24


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _limits(pomdp: POMDP | None, n_actions: int | None) -> tuple[int | None, int | None]:
    if pomdp is not None:
        return pomdp.n_states, pomdp.n_actions
    return None, n_actions


def loads_policy(text: str, path: str = "<string>", *, pomdp: POMDP | None = None, n_actions: int | None = None) -> AlphaVectorPolicy:
    """Parse the text of a SARSOP ``.policy`` file.

    Args:
        text, path: the XML and the name to use in errors.
        pomdp: if given, the vectors must have its number of states and the actions must be its.
        n_actions: the number of actions when no ``pomdp`` is given (default: the largest action + 1).

    Raises:
        PolicyFileError: ``path:line:col: message`` for malformed XML, missing or bad attributes,
            wrong vector lengths, actions out of range or MOMDP policies (``numObsValue > 1``).
    """
    if not isinstance(text, str):
        raise PolicyFileError(f"expected the file's text (str), found {type(text).__name__}", str(path))
    n_s, n_a = _limits(pomdp, n_actions)
    return _Reader(text, str(path)).policy(n_s, n_a)


def read_policy(path: str | os.PathLike[str], *, pomdp: POMDP | None = None, n_actions: int | None = None) -> AlphaVectorPolicy:
    """Read a SARSOP ``.policy`` file (see :func:`loads_policy`)."""
    raw = Path(path).read_bytes()
    # SARSOP declares ISO-8859-1; the content is ASCII either way.
    return loads_policy(raw.decode("latin-1"), str(path), pomdp=pomdp, n_actions=n_actions)


def _fmt(x: float) -> str:
    return repr(float(x)) if x != 0 else "0"


def dumps_policy(policy: AlphaVectorPolicy, model: str = "", *, sparse: bool | None = None) -> str:
    """The SARSOP XML text of ``policy``.

    Args:
        model: the value of the ``model`` attribute (usually the ``.pomdp`` file name).
        sparse: write ``SparseVector`` elements; ``None`` chooses per vector (sparse when fewer than
            a third of its entries are non-zero).

    Values are written in their shortest exact form, so :func:`loads_policy` gives back equal arrays.
    """
    k, n = policy.vectors.shape
    out = [
        '<?xml version="1.0" encoding="ISO-8859-1"?>',
        f'<Policy version="0.1" type="value" model={quoteattr(model)} '
        'xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="policyx.xsd">',
        f'<AlphaVector vectorLength="{n}" numObsValue="1" numVectors="{k}">',
    ]
    # format each distinct number once: an unfolded symmetric policy repeats a few thousand numbers
    # over tens of thousands of vectors
    values, inverse = np.unique(policy.vectors, return_inverse=True)
    texts = np.array([_fmt(v) for v in values], dtype=object)[inverse.reshape(policy.vectors.shape)]
    for vec, text, action in zip(policy.vectors, texts, policy.actions):
        nz = np.flatnonzero(vec)
        use_sparse = (nz.size * 3 < n) if sparse is None else sparse
        if use_sparse:
            entries = "".join(f"<Entry>{i} {text[i]}</Entry>" for i in nz)
            out.append(f'<SparseVector action="{int(action)}" obsValue="0">{entries}</SparseVector>')
        else:
            out.append(f'<Vector action="{int(action)}" obsValue="0">' + " ".join(text) + " </Vector>")
    out.append("</AlphaVector>")
    out.append("</Policy>")
    return "\n".join(out) + "\n"


def write_policy(policy: AlphaVectorPolicy, path: str | os.PathLike[str], model: str = "", *, sparse: bool | None = None) -> None:
    """Write ``policy`` to ``path`` atomically (see :func:`dumps_policy`)."""
    atomic_write(path, dumps_policy(policy, model, sparse=sparse).encode("latin-1", errors="xmlcharrefreplace"))
