"""The learning experiment's simulated users and a small seeded run (ideal pairs, no agent)."""

from __future__ import annotations

import random

from dialog.experiments.learning import OWN_ITEMS, OWN_PEOPLE, OWN_VERBS, SimUser, make_users, plain, run_experiment
from dialog.manager import Ask
from kb.request import Request
from lexicon.grammar import load_default


def test_users_repeat_with_the_seed() -> None:
    """The same seed gives the same users; another seed other ones."""
    a = make_users(20, random.Random(3))
    assert a == make_users(20, random.Random(3))
    assert a != make_users(20, random.Random(4))


def test_the_users_own_words_are_unknown_to_the_shipped_lexicon() -> None:
    """Every own word of the simulated users is one the robot must learn (none is in the default lexicon)."""
    known = load_default().words()
    own = set(OWN_VERBS) | {w for ws in OWN_ITEMS.values() for w in ws} | {p.split()[-1] for p in OWN_PEOPLE.values()}
    assert not own & known


def test_a_guidance_user_answers_an_item_question_with_the_plain_request() -> None:
    """Asked for an item it does not want, a guidance user says 'take me to dave'."""
    user = SimUser(Request("guidance", None, "dave"), "usher me to the janitor")
    assert user.answer(Ask(0, "ask", "item", None)) == plain(user).utterance == "take me to dave"


def test_a_small_run_learns_and_repeats() -> None:
    """With ideal pairs, held-out accuracy after 20 learning pairs is above the accuracy before (a
    statement is kept only once two pairs align it the same way, so 6 pairs of these varied users
    keep none), and a run repeated with the same seed gives the same numbers (a shorter one)."""
    kwargs = dict(seed=1, checkpoints=(0, 20), held_out=20, eval_dialogs=0, dialogs="pairs", progress=False)
    first = run_experiment(**kwargs)  # type: ignore[arg-type]
    assert [c.n for c in first] == [0, 20]
    assert first[1].learned_statements > 0
    assert first[1].accuracy > first[0].accuracy
    short = dict(kwargs, checkpoints=(0, 8), held_out=6)
    assert run_experiment(**short) == run_experiment(**short)  # type: ignore[arg-type]


def test_the_simulated_user_answers_the_report_check_and_who_it_is() -> None:
    """'Is that right?' gets yes for the wanted request and no for another; 'Who are you?' names the
    person the request is for (without these the experiment's dialogs ran to the turn cap)."""
    from dialog.experiments.learning import SimUser
    from dialog.agent import ReportCheck, SpeakerQuestion

    user = SimUser(Request("delivery", "coffee", "bob"), "ferry java to bob")
    assert user.answer(ReportCheck(Request("delivery", "coffee", "bob"), 0)) == "yes"
    assert user.answer(ReportCheck(Request("delivery", "coke", "bob"), 0)) == "no"
    assert user.answer(SpeakerQuestion()) == "i am bob"


# --------------------------------------------------------------------------- from a file of our own commands

from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

from dialog.experiments.learning import (  # noqa: E402
    FileReport,
    FileUser,
    LabelledCommand,
    judge_statements,
    read_commands,
    run_from_file,
)
from dialog.manager import Augment, Reword  # noqa: E402

DATA = Path(__file__).parent / "data" / "learning_commands.tsv"
HEADER = "text\ttask\titem\trecipient\twords\tkind\thalf\n"
#: A slice of the file: two words (a verb of going, a word for coffee), each in two training dialogs.
SLICE = ("could you get me a cup of joe", "take the joe to the boardroom", "scoot over to bob",
         "please scoot to the canteen", "bring a joe to bob", "scoot to the kitchen")
#: Development commands the shipped grammar reads as listed (tests/test_lexicon_commands.py checks all).
DEV = ("bring coffee to alice\tdelivery\tcoffee\talice", "go to the lab\tnavigation\t-\tlab",
       "take me to alice\tguidance\t-\talice", "get me coffee\tdelivery\tcoffee\tme")


def _slice(tmp_path: Path) -> tuple[Path, Path, list[LabelledCommand]]:
    lines = DATA.read_text(encoding="utf-8").splitlines()
    chosen = [line for line in lines if line.split("\t")[0] in SLICE]
    assert len(chosen) == len(SLICE)
    data = tmp_path / "slice.tsv"
    data.write_text(HEADER + "\n".join(chosen) + "\n", encoding="utf-8")
    dev = tmp_path / "dev.tsv"
    dev.write_text("text\ttask\titem\trecipient\n" + "\n".join(DEV) + "\n", encoding="utf-8")
    return data, dev, list(read_commands(data))


@pytest.fixture(scope="module")
def small_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[FileReport, Path, list[LabelledCommand]]:
    """One from-file run on the slice with the shipped policy, its workspace kept."""
    tmp = tmp_path_factory.mktemp("run")
    data, dev, rows = _slice(tmp)
    report = run_from_file(data, seed=0, dev_set=dev, workspace=tmp / "keep", progress=False)
    return report, tmp / "keep" / "robot", rows


def test_the_file_run_reports_its_halves_and_dialogs(small_run: tuple[FileReport, Path, list[LabelledCommand]]) -> None:
    """Counts come from the file; every training dialog has an outcome; a truthful user confirms no wrong
    request; accuracies are the shares of their counts."""
    report, _, rows = small_run
    train = [r for r in rows if r.half == "train"]
    test = [r for r in rows if r.half == "test"]
    assert (report.train, report.test) == (len(train), len(test))
    d = report.dialogs
    assert d.dialogs == len(train) == d.right + d.wrong + d.unconfirmed and d.wrong == 0
    assert [r.text for r in report.dialog_records] == [r.text for r in train]
    assert report.eval_before is not None and report.eval_after is not None
    assert report.eval_before.dialogs == report.eval_after.dialogs == len(test)
    assert report.accuracy_before == round(report.right_before / len(test), 4)
    assert report.accuracy_after == round(report.right_after / len(test), 4)
    assert [t[0] for t in report.test_rows] == [r.text for r in test]


def test_the_file_run_reads_the_test_half_with_the_grown_lexicon(
    small_run: tuple[FileReport, Path, list[LabelledCommand]],
) -> None:
    """Before: the shipped grammar's readings; after: the kept workspace's, the same as reading it again."""
    import lexicon
    from dialog.experiments.learning import read_request

    report, ws, rows = small_run
    shipped, grown = lexicon.load_default(), lexicon.workspace_lexicon(ws)
    for (text, label, before, after), row in zip(report.test_rows, [r for r in rows if r.half == "test"]):
        assert label == " ".join(row.label)
        assert before == " ".join(read_request(shipped, text)) and after == " ".join(read_request(grown, text))
    assert report.right_after == sum(t[1] == t[3] for t in report.test_rows)


def test_the_file_run_learns_and_judges_what_it_learned(small_run: tuple[FileReport, Path, list[LabelledCommand]]) -> None:
    """The training dialogs teach statements (kept or tentative); each judged right exactly when a label
    pairs its words with its constant; precision is the share of kept ones that are right."""
    from kb import KnowledgeBase

    report, ws, rows = small_run
    kb = KnowledgeBase(ws)
    own_type = {**{i: "it" for i in kb.items()}, **{p: "pe" for p in kb.recipients()}, **{r: "ro" for r in kb.rooms()}}
    labels = {w for r in rows for w in r.words}
    assert report.kept or report.tentative
    for s in report.kept + report.tentative:
        typed_right = s.value in kb.tasks() or own_type.get(s.value or "") == s.type
        assert s.right == ((s.phrase, s.value) in labels and typed_right), s
    kept = report.kept
    assert report.precision_kept == (round(sum(s.right for s in kept) / len(kept), 4) if kept else None)


def test_the_file_run_checks_the_development_set(small_run: tuple[FileReport, Path, list[LabelledCommand]]) -> None:
    """All of the development slice reads right before; the ones worse after are listed by name."""
    report, _, _ = small_run
    g = report.regression
    assert g is not None and g.rows == len(DEV) and g.right_before == len(DEV)
    assert g.right_after == len(DEV) - len(g.worse)
    assert {t for t, _ in g.worse} <= {line.split("\t")[0] for line in DEV}


def test_evaluation_dialogs_teach_nothing(tmp_path: Path, small_run: tuple[FileReport, Path, list[LabelledCommand]]) -> None:
    """The same run without the test half's dialogs learns the same lexicon, and the learned pairs hold
    only training commands: dialogs on the test half, before or after, leave nothing behind."""
    import json

    report, ws, rows = small_run
    data, dev, _ = _slice(tmp_path)
    quiet = run_from_file(data, seed=0, dev_set=dev, eval_dialogs=False, workspace=tmp_path / "keep", progress=False)
    assert quiet.eval_before is None and quiet.eval_after is None
    assert [s.text for s in quiet.kept] == [s.text for s in report.kept]
    assert [s.text for s in quiet.tentative] == [s.text for s in report.tentative]
    assert quiet.test_rows == report.test_rows
    from lexicon.learn import read_learned

    def statements(robot: Path) -> list[tuple[str, int]]:
        return [(str(s), s.evidence) for s in read_learned(robot / "lexicon").statements]

    assert statements(ws) == statements(tmp_path / "keep" / "robot")
    train = {r.text for r in rows if r.half == "train"}
    stored = [json.loads(line)["utterance"] for line in (ws / "pairs" / "pairs.jsonl").read_text().splitlines() if line.strip()]
    assert stored and set(stored) <= train


@dataclass(frozen=True, slots=True)
class _WordQuestion:
    """A stand-in for the agent's word question ("Does 'scoot' mean go?"): only its fields count."""

    words: tuple[str, ...]
    slot: str
    value: str


_SCOOT = LabelledCommand("please scoot to the canteen", "navigation", "-", "kitchen",
                         (("scoot", "navigation"), ("canteen", "kitchen")), half="train")
_JOE = LabelledCommand("could you get me a cup of joe", "delivery", "coffee", "me", (("joe", "coffee"),), half="train")
ROOMS = frozenset({"kitchen", "office", "lab", "conference_room"})


@pytest.mark.parametrize(
    "command, decision, answer",
    [
        (_SCOOT, _WordQuestion(("scoot",), "task", "navigation"), "yes"),
        (_SCOOT, _WordQuestion(("scoot",), "task", "delivery"), "no"),
        (_SCOOT, _WordQuestion(("canteen",), "recipient", "kitchen"), "yes"),
        (_SCOOT, _WordQuestion(("the", "canteen"), "recipient", "kitchen"), "no"),
        (_SCOOT, _WordQuestion(("please",), "task", "navigation"), "no"),
        (_JOE, _WordQuestion(("joe",), "item", "coffee"), "yes"),
        (_SCOOT, Reword(), "go to the kitchen"),
        (_JOE, Reword(), "bring a coffee to me"),
        (_SCOOT, Ask(0, "confirm", "recipient", "kitchen"), "yes"),
        (_SCOOT, Ask(0, "confirm", "recipient", "lab"), "no"),
        (_SCOOT, Ask(0, "ask", "recipient", None), "to the kitchen"),
        (_JOE, Ask(0, "ask", "item", None), "a coffee"),
        (_JOE, Ask(0, "confirm", "recipient", "alice"), "yes"),
        (_JOE, Augment("item"), "it is coffee"),
    ],
)
def test_the_file_user_answers_truthfully(command: LabelledCommand, decision: object, answer: str) -> None:
    """The user answers in plain words, and yes to a word question exactly when the file's label says it
    (the speaker, for 'me', is alice)."""
    assert FileUser(command, ROOMS, speaker="alice").answer(decision) == answer


def test_the_file_user_checks_the_report() -> None:
    """'Is that right?' is yes for the label's request ('me' being the user) and no for another."""
    from dialog.agent import ReportCheck

    user = FileUser(_JOE, ROOMS, speaker="alice")
    assert user.answer(ReportCheck(Request("delivery", "coffee", "alice"), 0)) == "yes"
    assert user.answer(ReportCheck(Request("delivery", "coke", "alice"), 0)) == "no"


@pytest.mark.parametrize(
    "line, right",
    [
        ("canteen :: kitchen:ro", True),
        ("canteen :: kitchen:pe", False),  # a room given a person's type
        ("the canteen :: kitchen:ro", False),  # not the labelled words
        ("canteen :: office:ro", False),
        ("scoot :- S/PP : (lambda $0:de (navigation:<de,ta> $0))", True),
        ("scoot :- S/NP : (lambda $0:it (delivery:<it,<de,ta>> $0 somewhere:ud))", False),
        ("canteen :- NP : kitchen:ro", True),
    ],
)
def test_a_learned_statement_is_right_when_a_label_says_it(line: str, right: bool) -> None:
    """Words, constant and (for a name) the entity's own type must match a label."""
    import lexicon

    parsed = lexicon.parse_lexicon(line)
    (statement,) = parsed.lexemes + parsed.entries
    labels = frozenset({("canteen", "kitchen"), ("scoot", "navigation")})
    (judged,) = judge_statements([statement], labels, lexicon.load_default(), "kept")
    assert judged.right is right


def test_the_command_line_writes_the_table_and_the_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``experiment learning --from FILE --json OUT``: the table on stdout, the same numbers in OUT; a
    file that cannot be read is one line on stderr and exit code 2."""
    import json

    from dialog.cli.app import main

    data, dev, rows = _slice(tmp_path)
    out = tmp_path / "report.json"
    argv = ["experiment", "learning", "--from", str(data), "--dev", str(dev), "--eval-dialogs", "0",
            "--no-ask-words", "--agent-policy", "report", "--json", str(out)]
    assert main(argv) == 0
    table = capsys.readouterr().out
    report = json.loads(out.read_text(encoding="utf-8"))
    assert report["train"] == sum(r.half == "train" for r in rows) and report["ask_words"] is False
    assert report["policy"] == "report" and report["eval_before"] is None
    assert f"| {report['right_before']} ({report['accuracy_before']:.3f}) | {report['right_after']} " in table
    bad = tmp_path / "bad.tsv"
    bad.write_text("text\ttask\n", encoding="utf-8")
    assert main(["experiment", "learning", "--from", str(bad)]) == 2
    assert "expected a header" in capsys.readouterr().err
