"""Every bad input a clear line: the table of bad inputs and the exact message each must produce.

Each row is one defect of the workspace and the service under bad input (issue "nothing lost,
nothing leaked, nothing half-done", "Tracebacks and silent failures"): before the change it gave
a traceback (invalid UTF-8 on chat's stdin, a KB with no request, a YAML file that is not UTF-8,
``--seed -5``, ``--idle-minutes nan``), or silently went on (a missing, empty or directory
``lexicon.ccg`` next to ``learned.ccg``: an empty grammar; a symbolic link out of the workspace:
followed, its target's content quoted). Now each ends with one ``path: message`` line (or an
argparse option error) and exit status 1 (2 for an option). The messages are written out here by
hand, as a person should read them; ``{ws}`` stands for the workspace.
"""

from __future__ import annotations

import io
import json
import shutil
from collections.abc import Callable
from pathlib import Path

import pytest

from dialog.cli.app import main

SECRET = "TOPSECRET-4711"

# --------------------------------------------------------------------------- options

#: (argv, the option error argparse must print); each exits 2 before any file is read.
BAD_OPTIONS: list[tuple[list[str], str]] = [
    (["chat", "--seed", "-5"], "ccgdialog chat: error: argument --seed: expected a whole number 0 or above, found '-5'"),
    (["chat", "--seed", "x"], "ccgdialog chat: error: argument --seed: expected a whole number 0 or above, found 'x'"),
    (["chat", "--max-turns", "0"], "ccgdialog chat: error: argument --max-turns: expected a whole number 1 or above, found '0'"),
    (["serve", "--idle-minutes", "nan"],
     "ccgdialog serve: error: argument --idle-minutes: expected a number above 0 (not nan or inf), found 'nan'"),
    (["serve", "--idle-minutes", "inf"],
     "ccgdialog serve: error: argument --idle-minutes: expected a number above 0 (not nan or inf), found 'inf'"),
    (["serve", "--idle-minutes", "-1"],
     "ccgdialog serve: error: argument --idle-minutes: expected a number above 0 (not nan or inf), found '-1'"),
    (["serve", "--seed", "-5"], "ccgdialog serve: error: argument --seed: expected a whole number 0 or above, found '-5'"),
    (["serve", "--max-sessions", "0"],
     "ccgdialog serve: error: argument --max-sessions: expected a whole number 1 or above, found '0'"),
    (["simulate", "--trials", "0"], "ccgdialog simulate: error: argument --trials: expected a whole number 1 or above, found '0'"),
    (["simulate", "--seed", "-1"], "ccgdialog simulate: error: argument --seed: expected a whole number 0 or above, found '-1'"),
    (["simulate", "--first", "-1"], "ccgdialog simulate: error: argument --first: expected a whole number 0 or above, found '-1'"),
    (["experiment", "--trials", "0"],
     "ccgdialog experiment: error: argument --trials: expected a whole number 1 or above, found '0'"),
    (["experiment", "--jobs", "0"], "ccgdialog experiment: error: argument --jobs: expected a whole number 1 or above, found '0'"),
    (["study", "init", "--preset", "paper-robot", "--seed", "-5"],
     "ccgdialog study init: error: argument --seed: expected a whole number 0 or above, found '-5'"),
    (["lexicon", "learn", "--seed", "-5"],
     "ccgdialog lexicon learn: error: argument --seed: expected a whole number 0 or above, found '-5'"),
    (["pomdp", "evaluate", "m.pomdp", "p.policy", "--time", "nan"],
     "ccgdialog pomdp evaluate: error: argument --time: expected a number above 0 (not nan or inf), found 'nan'"),
    (["pomdp", "evaluate", "m.pomdp", "p.policy", "--memory", "lots"],
     "ccgdialog pomdp evaluate: error: argument --memory: expected an amount of memory such as 2G or 512M, found 'lots'"),
]


@pytest.mark.parametrize(("argv", "message"), BAD_OPTIONS, ids=[" ".join(a) for a, _ in BAD_OPTIONS])
def test_bad_option_is_an_option_error(argv: list[str], message: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A bad number (a negative seed, nan minutes, zero trials) is argparse's option error, exit 2, saying
    what was expected (it was a numpy traceback mid-dialog, or a service that failed on its first session)."""
    with pytest.raises(SystemExit) as exited:
        main(argv)
    assert exited.value.code == 2
    assert capsys.readouterr().err.splitlines()[-1] == message


# --------------------------------------------------------------------------- workspaces


@pytest.fixture(scope="module")
def _template(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A workspace with the shipped domain, its lexicon and a learned.ccg (as after a confirmed dialog)."""
    from kb import KnowledgeBase
    from lexicon.grammar import workspace_lexicon_dir

    ws = tmp_path_factory.mktemp("template") / "ws"
    KnowledgeBase(ws)
    directory = workspace_lexicon_dir(ws)
    (directory / "learned.ccg").write_text("# Words learned from confirmed dialogs.\n", encoding="utf-8")
    return ws


@pytest.fixture
def ws(_template: Path, tmp_path: Path) -> Path:
    """A fresh copy of the template workspace, and beside it (outside it) a file holding a secret."""
    target = tmp_path / "ws"
    shutil.copytree(_template, target, symlinks=True)
    (tmp_path / "outside.txt").write_text(f"a: 1\n{SECRET} here\n", encoding="utf-8")
    return target


def _keep(ws: Path, kinds: tuple[str, ...]) -> None:
    """Keep only the domain.lp lines of these kinds (``task``, ``item``, ``recipient``, ``room``, ``role``)."""
    path = ws / "kb" / "domain.lp"
    lines = path.read_text(encoding="utf-8").splitlines(keepends=True)
    path.write_text("".join(line for line in lines if line.startswith(kinds)), encoding="utf-8")


def _write(name: str, data: bytes | str) -> Callable[[Path], None]:
    def change(ws: Path) -> None:
        path = ws / name
        if path.is_dir():
            shutil.rmtree(path)
        elif path.exists():
            path.unlink()
        path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8"))

    return change


def _directory(name: str) -> Callable[[Path], None]:
    def change(ws: Path) -> None:
        (ws / name).unlink()
        (ws / name).mkdir()

    return change


def _new_directory(name: str) -> Callable[[Path], None]:
    def change(ws: Path) -> None:
        (ws / name).unlink(missing_ok=True)
        (ws / name).mkdir()

    return change


def _remove(name: str) -> Callable[[Path], None]:
    return lambda ws: (ws / name).unlink()


def _link_out(name: str) -> Callable[[Path], None]:
    def change(ws: Path) -> None:
        path = ws / name
        if path.exists():
            path.unlink()
        path.symlink_to(ws.parent / "outside.txt")

    return change


def _only_delivery(ws: Path) -> None:
    """Tasks: delivery alone, which carries an item; items: none; people: as shipped."""
    _keep(ws, ("task(delivery)", "recipient", "room"))


NO_REQUEST = "{ws}/kb: the knowledge base allows no request, so the robot cannot run: "
NO_TASK = NO_REQUEST + "it has no task (add one with: ccgdialog kb add task NAME, and its facts, see docs/tasks.md)"
NO_DESTINATION = NO_REQUEST + (
    "no task has a destination_kind/2 fact, so no task goes anywhere "
    "(e.g. destination_kind(delivery, recipient). in an .lp file, see docs/tasks.md)"
)
NO_PLACE = NO_REQUEST + "it has no person or room for a task to go to (add one with: ccgdialog kb add recipient NAME)"
NO_ITEM = NO_REQUEST + "it has no item, and every task that can go somewhere carries one (add one with: ccgdialog kb add item NAME)"
EXCLUDED = NO_REQUEST + "its rules exclude every request (see excluded/3 and the rules of your own .lp files)"
LINK_OUT = "a symbolic link out of the workspace; refused"
YAML_DIRECTORY = ("expected a YAML file, found a directory; remove it or move it out of the workspace "
                  "(without the file the shipped settings are used)")
LEXICON = "{ws}/lexicon/lexicon.ccg: "
AGAIN = "to start again from the shipped one, remove it and {ws}/lexicon/types.txt (learned words are kept)"

#: (what is done to the workspace, the one line ``ccgdialog chat`` must print on stderr, with {ws}).
BAD_WORKSPACES: list[tuple[str, Callable[[Path], None], str]] = [
    # the KB: eleven ways to a knowledge base that allows no request
    ("empty domain.lp", _write("kb/domain.lp", ""), NO_TASK),
    ("domain.lp of comments only", _write("kb/domain.lp", "% nothing here\n% at all\n"), NO_TASK),
    ("domain.lp of items only", lambda ws: _keep(ws, ("item",)), NO_TASK),
    ("domain.lp without tasks", lambda ws: _keep(ws, ("item", "recipient", "room", "role")), NO_TASK),
    ("domain.lp of tasks only", lambda ws: _keep(ws, ("task",)), NO_PLACE),
    ("domain.lp without people or rooms", lambda ws: _keep(ws, ("task", "item")), NO_PLACE),
    ("delivery alone and no item", _only_delivery, NO_ITEM),
    ("empty requests.lp", _write("kb/requests.lp", ""), NO_DESTINATION),
    ("requests.lp without destination_kind", lambda ws: (ws / "kb" / "requests.lp").write_text(
        "".join(line for line in (ws / "kb" / "requests.lp").read_text(encoding="utf-8").splitlines(keepends=True)
                if not line.startswith("destination_kind")), encoding="utf-8"), NO_DESTINATION),
    ("a rule that excludes every request", _write("kb/mine.lp", "excluded(T, I, D) :- request_candidate(T, I, D).\n"
                                                  "request_candidate(T, I, D) :- task(T), entity(_, D), item(I).\n"
                                                  "request_candidate(T, none, D) :- task(T), entity(_, D).\n"), EXCLUDED),
    ("domain.lp a directory", _directory("kb/domain.lp"),
     "{ws}/kb/domain.lp: expected a program file, found a directory; move it out of the kb directory"),
    ("kb file linked out", _link_out("kb/mine.lp"), "{ws}/kb/mine.lp: " + LINK_OUT),
    # a .lp file that is not UTF-8: one line, as for the YAML files (it was path:line:col, the line and a caret)
    ("domain.lp not UTF-8", _write("kb/domain.lp", b"task(delivery).\nitem(coffee). \xff\n"),
     "{ws}/kb/domain.lp: not UTF-8 text (byte 0xff at line 2, column 15)"),
    ("domain.lp binary", _write("kb/domain.lp", b"\x1f\x8b\x08\x00\x00\x00"),
     "{ws}/kb/domain.lp: not UTF-8 text (byte 0x8b at line 1, column 2)"),
    # the YAML files
    ("agent.yaml not UTF-8", _write("agent.yaml", b"agent:\n  max_turns: \xff\n"),
     "{ws}/agent.yaml: not UTF-8 text (byte 0xff at line 2, column 14)"),
    ("nlg.yaml not UTF-8", _write("nlg.yaml", b"templates:\n  opening: \"Hall\xe9!\"\n"),
     "{ws}/nlg.yaml: not UTF-8 text (byte 0xe9 at line 2, column 17)"),
    ("dialog.yaml not UTF-8", _write("dialog.yaml", b"\xfe\xff"), "{ws}/dialog.yaml: not UTF-8 text (byte 0xfe at line 1, column 1)"),
    ("agent.yaml linked out", _link_out("agent.yaml"), "{ws}/agent.yaml: " + LINK_OUT),
    # a directory named like a YAML file: an error, never silently the shipped settings
    ("agent.yaml a directory", _new_directory("agent.yaml"), "{ws}/agent.yaml: " + YAML_DIRECTORY),
    ("nlg.yaml a directory", _new_directory("nlg.yaml"), "{ws}/nlg.yaml: " + YAML_DIRECTORY),
    ("dialog.yaml a directory", _new_directory("dialog.yaml"), "{ws}/dialog.yaml: " + YAML_DIRECTORY),
    ("agent.yaml with a key outside its sections", _write("agent.yaml", "policy: report\n"),
     "{ws}/agent.yaml: unknown section(s) policy: the parameters go under 'agent:' or 'manager:', indented"),
    ("nlg.yaml linked out", _link_out("nlg.yaml"), "{ws}/nlg.yaml: " + LINK_OUT),
    ("dialog.yaml linked out", _link_out("dialog.yaml"), "{ws}/dialog.yaml: " + LINK_OUT),
    # the lexicon, once learned.ccg exists
    ("lexicon.ccg missing", _remove("lexicon/lexicon.ccg"), LEXICON + (
        "missing: the robot's base lexicon is gone (only learned words are left, so no request parses); "
        "to get the shipped one back, remove {ws}/lexicon/types.txt (learned words are kept)")),
    ("lexicon.ccg empty", _write("lexicon/lexicon.ccg", ""),
     LEXICON + "empty: the robot's base lexicon holds no words, so no request parses; " + AGAIN),
    ("lexicon.ccg of comments only", _write("lexicon/lexicon.ccg", "# nothing\n\n   # still nothing\n"),
     LEXICON + "empty: the robot's base lexicon holds no words, so no request parses; " + AGAIN),
    ("lexicon.ccg a directory", _directory("lexicon/lexicon.ccg"),
     LEXICON + "expected the robot's base lexicon file, found a directory; " + AGAIN),
    ("lexicon file linked out", _link_out("lexicon/mine.ccg"), "{ws}/lexicon/mine.ccg: " + LINK_OUT),
    ("learned.ccg linked out", _link_out("lexicon/learned.ccg"), "{ws}/lexicon/learned.ccg: " + LINK_OUT),
    ("types.txt linked out", _link_out("lexicon/types.txt"), "{ws}/lexicon/types.txt: " + LINK_OUT),
]


@pytest.mark.parametrize(("change", "message"), [row[1:] for row in BAD_WORKSPACES], ids=[row[0] for row in BAD_WORKSPACES])
def test_bad_workspace_is_one_line(ws: Path, change: Callable[[Path], None], message: str,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """``ccgdialog chat`` on a broken workspace prints exactly one line ``ccgdialog: PATH: message`` and
    exits 1: no traceback, no dialog on an empty grammar, nothing of a linked file's content."""
    change(ws)
    assert main(["chat", "--workspace", str(ws), "--no-transcript"]) == 1
    captured = capsys.readouterr()
    assert captured.err == "ccgdialog: " + message.format(ws=ws) + "\n"
    assert "robot:" not in captured.out
    assert SECRET not in captured.err + captured.out


@pytest.mark.parametrize("name", ["empty domain.lp", "domain.lp without people or rooms", "a rule that excludes every request"])
def test_serve_refuses_a_kb_without_requests(ws: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    """``ccgdialog serve --no-warm`` on a KB with no request exits 1 at start with the same line, instead of
    serving and failing on every session (with warming it was a traceback)."""
    pytest.importorskip("fastapi")
    change, message = {row[0]: row[1:] for row in BAD_WORKSPACES}[name]
    change(ws)
    assert main(["serve", "--workspace", str(ws), "--port", "0", "--no-warm"]) == 1
    captured = capsys.readouterr()
    assert captured.err == "ccgdialog: " + message.format(ws=ws) + "\n"
    assert "serving" not in captured.out


@pytest.mark.parametrize("name", ["empty domain.lp", "domain.lp of tasks only", "delivery alone and no item",
                                  "a rule that excludes every request"])
def test_kb_check_says_why_no_request_is_possible(ws: Path, name: str, capsys: pytest.CaptureFixture[str]) -> None:
    """``ccgdialog kb check`` on a KB with no request: an error with the reason chat gives, exit 1 (it
    said only a generic warning and exited 0)."""
    change, message = {row[0]: row[1:] for row in BAD_WORKSPACES}[name]
    change(ws)
    assert main(["kb", "check", "--workspace", str(ws)]) == 1
    out = capsys.readouterr().out
    reason = message.format(ws=ws).split("so the robot cannot run: ", 1)[1]
    assert f"error: the knowledge base allows no request, so the robot cannot run: {reason}" in out
    assert out.rstrip().endswith("not ok: the robot cannot run on this knowledge base")


@pytest.mark.parametrize(("content", "message"), [
    (b"preset: paper-robot\nname: \"Caf\xe9\"\n", "{ws}/study/study.yaml: not UTF-8 text (byte 0xe9 at line 2, column 11)"),
    (None, "{ws}/study/study.yaml: " + LINK_OUT),
])
def test_bad_study_yaml(ws: Path, content: bytes | None, message: str, capsys: pytest.CaptureFixture[str]) -> None:
    """A ``study.yaml`` that is not UTF-8 (a traceback before), or a link out of the workspace (followed
    before), is one line from ``ccgdialog study report``."""
    path = ws / "study" / "study.yaml"
    path.parent.mkdir()
    if content is None:
        path.symlink_to(ws.parent / "outside.txt")
    else:
        path.write_bytes(content)
    assert main(["study", "report", "--workspace", str(ws)]) == 1
    captured = capsys.readouterr()
    assert captured.err == "ccgdialog: " + message.format(ws=ws) + "\n"
    assert SECRET not in captured.err + captured.out


def test_a_link_inside_the_workspace_is_read(ws: Path) -> None:
    """A symbolic link to another file of the same workspace is no escape: it is read as usual."""
    from kb import KnowledgeBase

    (ws / "extra" ).mkdir()
    (ws / "extra" / "cleaning.lp").write_text('task(cleaning). name(cleaning, "cleaning"). destination_kind(cleaning, room).\n',
                                              encoding="utf-8")
    (ws / "kb" / "cleaning.lp").symlink_to(ws / "extra" / "cleaning.lp")
    assert "cleaning" in KnowledgeBase(ws).tasks()


# --------------------------------------------------------------------------- chat's stdin


def test_chat_reads_invalid_utf8_with_replacement_characters(ws: Path) -> None:
    """Bytes that are not UTF-8 on chat's stdin: the dialog goes on (the bad bytes are two U+FFFD the robot
    does not know, the rest is the request), a note names the line, and the transcript is written
    (it was a UnicodeEncodeError traceback from the transcript writer)."""
    from dialog.cli.chat import run_chat

    stdin = io.TextIOWrapper(io.BytesIO(b"bring \xff\xfe coffee to bob\nyes\n"), encoding="utf-8")
    out, err = io.StringIO(), io.StringIO()
    assert run_chat(ws, stdin=stdin, stdout=out, stderr=err) == 0
    assert "you:   bring \ufffd\ufffd coffee to bob\n" in out.getvalue()
    assert "request: <delivery, coffee, bob>\n" in out.getvalue()
    assert "(line 1: not UTF-8 text (byte 0xff); read with replacement characters)\n" in err.getvalue()
    (transcript,) = (ws / "transcripts").glob("*.jsonl")
    turns = [json.loads(line) for line in transcript.read_text(encoding="utf-8").splitlines()]
    assert any("bring \ufffd\ufffd coffee to bob" in json.dumps(turn, ensure_ascii=False) for turn in turns)


def test_agent_replaces_lone_surrogates(ws: Path) -> None:
    """A line holding lone surrogates (``surrogateescape`` bytes, or ``"\\udcff"`` sent as JSON to the
    service) is heard with U+FFFD in their place, so the transcript is written."""
    from dialog.agent import Agent

    agent = Agent(ws, params={"transcript": True})
    agent.start()
    agent.respond("bring \udcff coffee to bob \ud800")
    assert agent.transcript_path is not None
    text = agent.transcript_path.read_text(encoding="utf-8")
    assert "bring \ufffd coffee to bob \ufffd" in text
    agent.abandon()


# --------------------------------------------------------------------------- bounded evaluation


UNIFORM = "discount: 0.95\nvalues: reward\nstates: {n}\nactions: 2\nobservations: 2\nT: * uniform\nO: * uniform\nR: * : * : * : * 1\n"


def _uniform_model(tmp_path: Path, n: int) -> tuple[Path, Path]:
    """A model of ``n`` states where every step pays 1, and a one-vector policy for it."""
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp.policy import AlphaVectorPolicy
    from dialog.pomdp.policyfile import write_policy

    model = tmp_path / "u.pomdp"
    model.write_text(UNIFORM.format(n=n), encoding="ascii")
    pomdp = read_pomdp(model)
    import numpy as np

    policy = AlphaVectorPolicy(np.full((1, pomdp.n_states), 20.0), np.array([0]), pomdp.n_actions)
    path = tmp_path / "u.policy"
    write_policy(policy, path, model=model.name)
    return model, path


def test_evaluation_cut_by_time_counts_the_steps_done(tmp_path: Path) -> None:
    """A time limit shorter than one step of the first chunk cuts every run after its first step, which
    pays 1: the mean is 1 exactly, one turn per run, and the evaluation says it was stopped (without a
    limit the same runs go on until discounting makes rewards negligible: a mean near 1/(1-0.95) = 20)."""
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp.evaluate import simulate
    from dialog.pomdp.policyfile import read_policy

    model, policy_path = _uniform_model(tmp_path, 4)
    pomdp = read_pomdp(model)
    policy = read_policy(policy_path, pomdp=pomdp)
    ev = simulate(pomdp, policy, sims=40, seed=0, chunk=40, time_limit=1e-9)
    assert (ev.stopped, ev.cut_at, ev.sims, ev.requested) == ("time", 1, 40, 40)
    assert ev.mean == pytest.approx(1.0) and ev.mean_turns == pytest.approx(1.0)
    full = simulate(pomdp, policy, sims=40, seed=0, chunk=40)
    assert full.stopped == "" and full.mean == pytest.approx(20.0, abs=0.01)


def test_evaluation_stops_between_chunks(tmp_path: Path) -> None:
    """With chunks of 10 runs and a limit that runs out in the first, the later chunks are not started:
    the runs reported are the first chunk's, cut (the time is checked before every step but the first)."""
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp.evaluate import simulate
    from dialog.pomdp.policyfile import read_policy

    model, policy_path = _uniform_model(tmp_path, 4)
    pomdp = read_pomdp(model)
    ev = simulate(pomdp, read_policy(policy_path, pomdp=pomdp), sims=100, seed=0, chunk=10, time_limit=1e-9)
    assert (ev.sims, ev.requested, ev.stopped) == (10, 100, "time")


def test_evaluate_cli_time_and_memory(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``pomdp evaluate --time`` reports the runs done with a note (it ran past 150 s silently before);
    ``--memory`` below the sampling tables refuses the model with the numbers, exit 1; progress lines
    go to stderr."""
    model, policy = _uniform_model(tmp_path, 30)
    assert main(["pomdp", "evaluate", str(model), str(policy), "--time", "1e-9", "--sims", "300", "--json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert (data["stopped"], data["cut_at"], data["sims"], data["requested"]) == ("time", 1, 256, 300)
    assert data["mean"] == pytest.approx(1.0)
    assert "ccgdialog pomdp: note: the time limit of 1e-09 s cut the first 256 runs after 1 steps" in captured.err
    assert main(["pomdp", "evaluate", str(model), str(policy), "--memory", "1K"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"ccgdialog pomdp: {model}: the model is too large to evaluate here: its sampling tables need about ")
    assert err.rstrip().endswith("but 0.0 MiB of memory may be used")
    assert main(["pomdp", "evaluate", str(model), str(policy), "--sims", "20", "--progress", "lines"]) == 0
    assert "evaluating u.policy: 20 of 20 runs in " in capsys.readouterr().err


def test_evaluation_chunk_fits_the_budget(tmp_path: Path) -> None:
    """The chunk shrinks to what the memory budget leaves after the tables; tables alone too large: refused."""
    from dialog.pomdp.cassandra import read_pomdp
    from dialog.pomdp.evaluate import EvaluationTooLarge, evaluation_bytes, fitting_chunk
    from dialog.pomdp.policyfile import read_policy

    model, policy_path = _uniform_model(tmp_path, 30)
    pomdp = read_pomdp(model)
    policy = read_policy(policy_path, pomdp=pomdp)
    fixed, per_run = evaluation_bytes(pomdp, policy)
    assert per_run == 4 * 8 * 30  # four belief rows of 30 numbers
    assert fitting_chunk(pomdp, policy, fixed + 10 * per_run, 256) == 10
    assert fitting_chunk(pomdp, policy, 1 << 30, 256) == 256
    with pytest.raises(EvaluationTooLarge, match="too large to evaluate here"):
        fitting_chunk(pomdp, policy, fixed, 256)
