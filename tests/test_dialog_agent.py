"""The paper's story at the language level: the agent, its KB and lexicon growing together."""

from __future__ import annotations

import io
import json
import shutil
from pathlib import Path

import pytest

from dialog.cli.chat import run_chat
from dialog.experiments.demo import ScriptedUser
from dialog.agent import Agent, AgentError, extract_name
from dialog.manager import Augment
from kb import KnowledgeBase
from kb.request import Request
from lexicon.grammar import workspace_lexicon, workspace_lexicon_dir

#: Most tests use the instant report policy (report values + lookahead; no solving), so they test
#: the agent, not the solver; test_story_with_solved_policy runs the solver path (a fixed number of
#: trials, so the policy does not depend on the machine's speed).
PARAMS = {"policy": "report"}
# The re-solve after learning a name in the foreground, before the reply (tests/test_background_solve.py has the other way).
SOLVED = {"solve_iterations": 2, "solve_seconds": 5.0, "augment_solve_seconds": 1.0, "background_solve": False}
DEFAULT_PEOPLE = {"alice", "bob", "carol", "dave", "ellen"}
DEFAULT_ITEMS = {"coffee", "coke", "hamburger", "sandwich", "apple"}


@pytest.fixture
def workspace(tmp_path: Path) -> Path:
    """A fresh workspace."""
    return tmp_path / "ws"


@pytest.fixture(scope="session")
def solved_policies(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Solve the default domain's dialog POMDP once per test session; return the policy cache
    (both tracks solved, not taken from the shipped policies)."""
    ws = tmp_path_factory.mktemp("solved")
    Agent(ws, params=SOLVED, shipped=False)
    return ws / "policies"


@pytest.fixture
def solved_workspace(tmp_path: Path, solved_policies: Path) -> Path:
    """A fresh workspace whose policy cache holds the solved default-domain policy."""
    ws = tmp_path / "solved"
    shutil.copytree(solved_policies, ws / "policies")
    return ws


def play(agent: Agent, user: ScriptedUser, noise: dict[int, str] | None = None, limit: int = 40):
    """Run a dialog with ``user``; before the answer at prompt ``k`` first send ``noise[k]``."""
    agent.start()
    responses = []
    prompt = 0
    while not agent.done and len(responses) < limit:
        if noise and prompt in noise:
            responses.append(agent.respond(noise[prompt]))
            if agent.done:
                break
        responses.append(agent.respond(user.answer(agent.pending)))
        prompt += 1
    return responses


def test_story_learns_nate(workspace: Path) -> None:
    """A user who wants coffee for nate (unknown): the dialog ends with <delivery, coffee, nate>,
    nate in the KB, nate in the workspace lexicon, and says so in the response."""
    agent = Agent(workspace, params=PARAMS)
    responses = play(agent, ScriptedUser("delivery", "coffee", "Nate"))
    last = responses[-1]
    assert last.done
    assert last.request == Request("delivery", "coffee", "nate")
    assert [(l.kind, l.identifier, l.words) for l in last.learned] == [("recipient", "nate", ("nate",))]
    assert any(r.action == "augment-recipient" for r in responses)
    # the report asks "Is that right?"; the user's yes ends the dialog confirmed
    assert responses[-2].text.lower().endswith("i will bring the coffee to nate. is that right?")
    assert last.confirmed and not last.undone
    kb = KnowledgeBase(workspace)
    assert "nate" in {e.identifier for e in kb.entities("recipient")}
    assert Request("delivery", "coffee", "nate") in kb.requests()
    lexicon_text = "".join(p.read_text() for p in workspace_lexicon_dir(workspace).glob("*.ccg"))
    assert "nate :: nate:pe" in lexicon_text


def test_story_with_solved_policy(solved_workspace: Path) -> None:
    """The same story with solved policies (the cached ones, then a warm re-solve after learning
    nate, stored in the policy cache): it ends with the request and nate learned. Both tracks'
    POMDPs are solved and cached, before and after learning: four policies."""
    agent = Agent(solved_workspace, params=SOLVED)
    assert agent.policy_origin == "cache" and agent.knowledge_policy_origin == "cache"
    responses = play(agent, ScriptedUser())
    assert responses[-1].request == Request("delivery", "coffee", "nate")
    assert [l.identifier for l in responses[-1].learned] == ["nate"]
    # the knowledge track's policy is the one solved for the grown knowledge model (nate added)
    assert getattr(agent.knowledge_policy, "n_states", None) == agent.manager.knowledge.pomdp.n_states
    assert len(list((solved_workspace / "policies").glob("*.policy"))) == 4
    again = Agent(solved_workspace, params=SOLVED)
    assert again.policy_origin == "cache" and again.knowledge_policy_origin == "cache"


def test_second_session_understands_nate(workspace: Path) -> None:
    """After the story, a new agent on the same workspace parses "bring coffee to nate" at once:
    all three observations come from the parse (none random), and the request is reported."""
    play(Agent(workspace, params=PARAMS), ScriptedUser())
    agent = Agent(workspace, seed=1, params=PARAMS)
    agent.start()
    first = agent.respond("bring coffee to nate")
    assert ("ask-recipient", "recipient-nate") in first.observations
    assert ("ask-item", "item-coffee") in first.observations
    assert "random" not in first.note
    user = ScriptedUser("delivery", "coffee", "nate")
    while not agent.done:
        last = agent.respond(user.answer(agent.pending))
        first = last
    assert first.request == Request("delivery", "coffee", "nate")
    assert not agent.learned  # nothing new to learn
    parse = workspace_lexicon(workspace).parse("bring coffee to nate")
    assert parse.unknown_words == ()


@pytest.mark.parametrize(
    "user",
    [ScriptedUser("delivery", "coffee", "Bob"), ScriptedUser("guidance", None, "Carol"), ScriptedUser("delivery", "apple", "Ellen")],
    ids=str,
)
def test_known_words_few_turns(solved_workspace: Path, user: ScriptedUser) -> None:
    """A request in known words ends with the right request in at most 4 answers and learns nothing
    (solved policy)."""
    agent = Agent(solved_workspace, params=SOLVED)
    responses = play(agent, user)
    assert responses[-1].done
    assert len(responses) <= 4
    assert responses[-1].request == Request(user.task, user.item, user.recipient.lower())
    assert not responses[-1].learned


BAD_INPUTS = ["", "   ", "asdf qwer zxcv", "x" * 10_000, "\x00\x1b[2J", "bring bring to to to"]


def test_bad_input_at_every_prompt_keeps_dialog_going(workspace: Path) -> None:
    """Empty lines, gibberish, 10,000 characters and control characters before every answer:
    no exception, the dialog ends (report or turn cap), the KB and lexicon keep every entity."""
    agent = Agent(workspace, seed=3, params=PARAMS)
    noise = {k: BAD_INPUTS[k % len(BAD_INPUTS)] for k in range(40)}
    responses = play(agent, ScriptedUser(), noise=noise, limit=60)
    assert agent.done
    kb = KnowledgeBase(workspace)
    assert DEFAULT_PEOPLE <= {e.identifier for e in kb.entities("recipient")}
    assert DEFAULT_ITEMS <= {e.identifier for e in kb.entities("item")}
    grammar = workspace_lexicon(workspace)
    assert grammar.parse("bring coffee to alice").readings
    assert len(agent.turns) == len(responses) + 1  # every turn is in the transcript
    assert all(len(json.dumps(t)) < 20_000 for t in agent.turns)  # long input was cut


HOSTILE_NAMES = [
    "bob). item(x",
    "x :- y.",
    'nate". recipient(evil',
    "nate :: nate:pe",
    "#include \"/etc/passwd\".",
    "% comment",
    "a\\b",
    "zork blurp quux frob nitz",  # five unknown words: more than a name may have
    "",
]


def test_hostile_names_are_refused_and_dialog_goes_on(workspace: Path) -> None:
    """At the name prompt, names that try to inject ASP or lexicon syntax are refused (the robot
    asks again, nothing is written); then "Nate" is learned and the dialog ends right."""
    agent = Agent(workspace, params={**PARAMS, "max_name_attempts": 100})
    user = ScriptedUser()
    agent.start()
    before_lexicon = None
    refused = 0
    while not agent.done:
        if isinstance(agent.pending, Augment) and refused < len(HOSTILE_NAMES):
            if before_lexicon is None:
                before_lexicon = {p.name: p.read_text() for p in workspace_lexicon_dir(workspace).glob("*.ccg")}
                before_kb = KnowledgeBase(workspace).entities()
            response = agent.respond(HOSTILE_NAMES[refused])
            refused += 1
            assert isinstance(agent.pending, Augment), response.text
            assert "Sorry" in response.text
            assert {p.name: p.read_text() for p in workspace_lexicon_dir(workspace).glob("*.ccg")} == before_lexicon
            assert KnowledgeBase(workspace).entities() == before_kb
            continue
        last = agent.respond(user.answer(agent.pending))
    assert refused == len(HOSTILE_NAMES)
    assert last.request == Request("delivery", "coffee", "nate")
    people = {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    assert people == DEFAULT_PEOPLE | {"nate"}


def test_known_name_is_not_added_twice(workspace: Path) -> None:
    """If the "new" person turns out to be bob, the robot asks whether the word it did not know is
    another word for him; "no": it adds nothing and takes Bob as the answer."""
    agent = Agent(workspace, params=PARAMS)
    user = ScriptedUser()
    agent.start()
    while not isinstance(agent.pending, Augment):
        agent.respond(user.answer(agent.pending))
    assert agent.respond("his name is Bob").text == "Is 'nate' another word for Bob?"
    response = agent.respond("no")
    assert response.text.startswith("All right, Bob then.")
    assert not response.learned
    assert ("ask-recipient", "recipient-bob") in response.observations
    assert {e.identifier for e in KnowledgeBase(workspace).entities("recipient")} == DEFAULT_PEOPLE


def test_turn_cap_ends_clearly(workspace: Path) -> None:
    """With max_turns = 3 and only gibberish, the third answer ends the dialog with no request."""
    agent = Agent(workspace, params={**PARAMS, "max_turns": 3, "manager": {"tau_b": 1.0, "ef_threshold": 100}})
    agent.start()
    responses = [agent.respond("qwerty") for _ in range(3)]
    assert [r.done for r in responses] == [False, False, True]
    assert responses[-1].request is None
    assert "3 turns" in responses[-1].text
    with pytest.raises(AgentError):
        agent.respond("hello")


def test_api_misuse_raises(workspace: Path) -> None:
    """respond() before start() and a second start() are errors, not silent no-ops."""
    agent = Agent(workspace, params=PARAMS)
    with pytest.raises(AgentError):
        agent.respond("hi")
    agent.start()
    with pytest.raises(AgentError):
        agent.start()


def test_transcript_records_each_turn(workspace: Path) -> None:
    """The JSON-lines transcript has the opening and one line per answer with text, readings,
    observations, action, entropies and KB changes (the learned nate)."""
    agent = Agent(workspace, params=PARAMS)
    responses = play(agent, ScriptedUser())
    path = agent.transcript_path
    assert path is not None and path.parent == workspace / "transcripts"
    lines = [json.loads(line) for line in path.read_text().splitlines()]
    assert len(lines) == len(responses) + 1
    for entry in lines[1:]:
        assert {"user", "robot", "readings", "observations", "action", "entropy", "entropy_plus", "kb_changes"} <= set(entry)
    changes = [c for entry in lines for c in entry.get("kb_changes", [])]
    assert changes == [{"kind": "recipient", "identifier": "nate", "surface": "Nate", "words": ["nate"]}]
    assert lines[-1]["request"] == "<delivery, coffee, nate>"


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("Nate", ("Nate", ("nate",))),
        ("His name is Nate.", ("Nate", ("nate",))),
        ("their name is Mary Ann please", ("Mary Ann", ("mary", "ann"))),
        ("it's Dennis!", ("Dennis", ("dennis",))),
        ("its called a latte", ("latte", ("latte",))),  # typed without the apostrophe
        ("shes called Priya", ("Priya", ("priya",))),
        ("thats a flat white", ("flat white", ("flat", "white"))),
        ("Itsuki", ("Itsuki", ("itsuki",))),
        ("  the item is pop ", ("pop", ("pop",))),
        ("bob). item(x", None),
        ("x :- y", None),
        ("", None),
        ("his name is", None),
        ("one two three four", None),
        ("x" * 10_000, None),
        ("1234", None),
    ],
)
def test_extract_name(text: str, expected) -> None:
    """Names come from the answer's words with fillers stripped; syntax characters are refused."""
    from dialog.agent import load_agent_params

    p = load_agent_params()
    assert extract_name(text, p.name_fillers, p.name_trailers, p.max_name_words) == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("it is for Nate", "Nate"),
        ("bring coffee to Nate", "Nate"),
        ("Mary Ann", "Mary Ann"),
        ("please take me to Mary Ann", "Mary Ann"),
        ("it is bob", "bob"),
        # a person's name never takes a known word after it
        ("Hiroshi, yes", "Hiroshi"),
        ("hiroshi bob", "hiroshi"),
        ("hiroshi now", "hiroshi"),
        ("priya from the lab", "priya"),
    ],
)
def test_extract_name_keeps_the_unknown_run(text: str, expected: str) -> None:
    """With the grammar's words, the one run of unknown words is the name."""
    from dialog.agent import load_agent_params
    from lexicon.grammar import load_default

    p = load_agent_params()
    found = extract_name(text, p.name_fillers, p.name_trailers, p.max_name_words, load_default().words())
    assert found is not None and found[0] == expected


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("it's called a flat white", "flat white"),
        ("flat white please", "flat white"),
        ("a flat white.", "flat white"),
        ("latte for alice", "latte"),
        ("zorp, yes", "zorp"),
        ("zorp. no", "zorp"),
        ("zorp ok", "zorp"),
        ("zorp, coffee", "zorp"),
    ],
)
def test_an_items_name_may_end_in_a_known_word(text: str, expected: str) -> None:
    """An item's name keeps the known words after its unknown run ("a flat white"), but not across
    punctuation, over a yes, no or filler, or over a word that joins a sentence."""
    from dialog.agent import load_agent_params
    from lexicon.grammar import load_default

    p = load_agent_params()
    found = extract_name(text, p.name_fillers, p.name_trailers, p.max_name_words, load_default().words(), known_ending=True)
    assert found is not None and found[0] == expected


def test_chat_reads_lines_from_stdin(workspace: Path) -> None:
    """`printf ... | ccgdialog chat`: lines from a non-terminal stdin, both sides printed, exit 0 at the end."""
    user_lines = "\n".join(["bring coffee to bob"] + ["yes"] * 4 + ["a coffee", "it is for bob"] * 6) + "\n"
    out, err = io.StringIO(), io.StringIO()
    status = run_chat(workspace=workspace, stdin=io.StringIO(user_lines), stdout=out, stderr=err, max_turns=12, params=PARAMS)
    text = out.getvalue()
    assert status == 0
    assert text.startswith("robot: How can I help you?\nyou:   bring coffee to bob\n")
    assert "request:" in text


def test_chat_input_ends_early(workspace: Path) -> None:
    """If stdin ends before the dialog, chat says so and exits 1."""
    out, err = io.StringIO(), io.StringIO()
    assert run_chat(workspace=workspace, stdin=io.StringIO("bring coffee\n"), stdout=out, stderr=err, params=PARAMS) == 1
    assert "input ended" in err.getvalue()


def test_chat_demo_and_explain(workspace: Path) -> None:
    """`ccgdialog chat --demo --explain` runs the coffee-for-Nate story and marks explanations."""
    out, err = io.StringIO(), io.StringIO()
    status = run_chat(workspace=workspace, demo=True, explain=True, stdin=io.StringIO(""), stdout=out, stderr=err, params=PARAMS)
    text = out.getvalue()
    assert status == 0
    assert "I will bring the coffee to Nate. Is that right?\n" in text
    assert "you:   yes\n" in text and "confirmed: yes" in text
    assert "learned: recipient nate (Nate)" in text
    assert "[explain] H(b) =" in text and "EF = " in text


def test_unknown_item_is_learned(workspace: Path) -> None:
    """A user who wants pop (an item the robot does not know) for bob: the robot asks for the item's
    name, learns pop as an item (lexeme pop :: pop:it) and reports <delivery, pop, bob>."""
    agent = Agent(workspace, params=PARAMS)
    responses = play(agent, ScriptedUser("delivery", "pop", "Bob"))
    assert responses[-1].request == Request("delivery", "pop", "bob")
    assert [(l.kind, l.identifier) for l in responses[-1].learned] == [("item", "pop")]
    assert any(r.action == "augment-item" for r in responses)
    lexicon_text = "".join(p.read_text() for p in workspace_lexicon_dir(workspace).glob("*.ccg"))
    assert "pop :: pop:it" in lexicon_text


def test_multiword_name_parses_later(workspace: Path) -> None:
    """"Mary Ann" becomes one entity (identifier mary_ann) whose two words parse in the next session."""
    agent = Agent(workspace, params=PARAMS)
    responses = play(agent, ScriptedUser("delivery", "coffee", "Mary Ann"))
    assert [(l.identifier, l.words) for l in responses[-1].learned] == [("mary_ann", ("mary", "ann"))]
    assert responses[-1].request == Request("delivery", "coffee", "mary_ann")
    again = Agent(workspace, params=PARAMS)
    again.start()
    first = again.respond("bring coffee to mary ann")
    assert ("ask-recipient", "recipient-mary_ann") in first.observations


def test_lexicon_refusal_rolls_back_kb(workspace: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """If the lexicon writer refuses the new word, the KB entity is removed again, the robot asks for
    the name again, and the dialog goes on."""
    from dialog import _agent_backends
    from lexicon.errors import LexiconWriteError

    agent = Agent(workspace, params=PARAMS)
    user = ScriptedUser()
    agent.start()
    while not isinstance(agent.pending, Augment):
        agent.respond(user.answer(agent.pending))
    real = _agent_backends.add_word

    def refuse(*args, **kwargs):
        raise LexiconWriteError("refused for the test")

    monkeypatch.setattr(_agent_backends, "add_word", refuse)
    response = agent.respond("Nate")
    assert "Sorry" in response.text and "refused for the test" in response.note
    assert "nate" not in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    monkeypatch.setattr(_agent_backends, "add_word", real)
    while not agent.done:
        last = agent.respond(user.answer(agent.pending))
    assert last.request == Request("delivery", "coffee", "nate")


def test_input_that_ends_before_the_dialog_takes_back_what_it_taught(workspace: Path) -> None:
    """The person learns Nate to the robot and leaves before "Is that right?" is answered: nate is
    removed from the KB and the lexicon again (nothing is learned from an unconfirmed dialog)."""
    out, err = io.StringIO(), io.StringIO()
    code = run_chat(workspace=workspace, transcript=False, params=PARAMS, stdin=io.StringIO("bring coffee to nate\nit is for nate\n"),
                    stdout=out, stderr=err)
    assert code == 1 and "input ended before the dialog did" in err.getvalue()
    assert "Thank you, now I know Nate" in out.getvalue()
    assert "undone: recipient nate (Nate) removed" in out.getvalue()
    assert "nate" not in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
    assert workspace_lexicon(workspace).parse("bring coffee to nate").unknown_words == ("nate",)


def test_a_terminated_chat_takes_back_what_it_taught(tmp_path: Path) -> None:
    """SIGTERM (or SIGHUP, a closed terminal) in the middle of a dialog ends it as "bye" does."""
    import os
    import signal
    import subprocess
    import sys
    import time

    ws = tmp_path / "ws"
    (ws).mkdir()
    (ws / "agent.yaml").write_text("agent:\n  policy: report\n", encoding="utf-8")
    chat = subprocess.Popen([sys.executable, "-m", "dialog.cli", "chat", "--workspace", str(ws), "--no-transcript"],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert chat.stdin is not None and chat.stdout is not None
    # nothing after the name: a further "nate" could answer "Is that right?" (a restated request is a
    # yes) before the signal lands, and a confirmed dialog keeps Nate
    for line in ("bring coffee to nate", "it is for nate"):
        chat.stdin.write(line + "\n")
    chat.stdin.flush()
    deadline = time.monotonic() + 120
    seen = ""
    while "now I know Nate" not in seen and time.monotonic() < deadline:
        seen += chat.stdout.readline()
    assert "now I know Nate" in seen
    assert "nate" in {e.identifier for e in KnowledgeBase(ws).entities("recipient")}
    os.kill(chat.pid, signal.SIGTERM)
    rest, _ = chat.communicate(timeout=60)
    assert chat.returncode == 130
    assert "undone: recipient nate (Nate) removed" in rest
    assert "nate" not in {e.identifier for e in KnowledgeBase(ws).entities("recipient")}


def test_an_interrupt_with_the_terminal_gone_still_takes_back_what_was_taught(workspace: Path) -> None:
    """A closed terminal: SIGHUP arrives (as KeyboardInterrupt) and writing to the terminal fails with
    EIO. The undo comes first, so nate is removed all the same."""

    class Terminal(io.StringIO):
        gone = False

        def write(self, text: str) -> int:
            if self.gone:
                raise OSError(5, "Input/output error")
            return super().write(text)

    err = Terminal()

    class Lines(io.StringIO):
        def readline(self, *args: object) -> str:  # type: ignore[override]
            line = super().readline()
            if not line:  # the terminal closes while the robot waits for "Is that right?"
                err.gone = True
                raise KeyboardInterrupt
            return line

    out = io.StringIO()
    code = run_chat(workspace=workspace, transcript=False, params=PARAMS, stdin=Lines("bring coffee to nate\nit is for nate\n"),
                    stdout=out, stderr=err)
    assert code == 130
    assert "Thank you, now I know Nate" in out.getvalue()
    assert "nate" not in {e.identifier for e in KnowledgeBase(workspace).entities("recipient")}
