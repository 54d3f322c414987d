"""End to end: the browser page in headless Chromium against a real ``ccgdialog serve``.

The server runs in a subprocess on a fresh workspace and a free loopback port; playwright drives
Debian's ``chromium`` package (never a browser playwright downloads). A person who only uses the
keyboard asks for coffee for Nate, a person the robot does not know, answers the robot's questions
by reading its lines, teaches it the name, fills the survey and submits it; then the stored row
(admin export and the SQLite file), the learned name in the workspace's KB, the requests the page
made (loopback only) and its console (no errors) are checked.

The microphone test speaks "bring a coffee to alice" (espeak-ng) into Chromium's fake capture
device, presses the page's Speak button and reads what the server heard beside the robot's reply.

Without playwright or chromium the tests are skipped, except when ``CCGDIALOG_REQUIRE_BROWSER=1``
(``.ci/run`` sets it), when they fail; the microphone test also needs espeak-ng and the voice extra
(pocketsphinx, python-multipart), and is skipped without them except when ``CCGDIALOG_REQUIRE_VOICE=1``
(``.ci/run`` sets it too). ``CCGDIALOG_CHROMIUM`` names another chromium binary;
``CCGDIALOG_WEB_SCREENSHOT=FILE`` saves a mid-dialog view of the page (docs/img/web-page.png is one,
taken the same way on a ``study init --preset paper-robot`` workspace, whose cards are the study's).
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import sqlite3
import subprocess
import sys
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

import pytest

ADMIN_TOKEN = "browser-test-token"
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
]
TURN_TIMEOUT_MS = 60_000  # a turn that learns a name re-solves the dialog policy (1-2 s on a quiet machine, 10 s busy)
MAX_TURNS = 14
INPUT_LABEL = "Your message to the robot"


def _need_browser() -> str:
    """The chromium binary, or skip (fail under CCGDIALOG_REQUIRE_BROWSER=1) saying what is missing."""
    reason = None
    exe = None
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        reason = "the Python package playwright is not installed (pip install '.[test]')"
    named = os.environ.get("CCGDIALOG_CHROMIUM")
    if named:
        exe = named if os.access(named, os.X_OK) else None
        if reason is None and exe is None:
            reason = f"CCGDIALOG_CHROMIUM names {named!r}, which is not an executable file"
    else:
        exe = shutil.which("chromium") or shutil.which("chromium-browser")
        if reason is None and exe is None:
            reason = "Debian's chromium is not installed (apt-get install chromium; .ci/run installs it)"
    if reason is not None or exe is None:
        if os.environ.get("CCGDIALOG_REQUIRE_BROWSER") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_BROWSER=1 but {reason}", pytrace=False)
        pytest.skip(str(reason))
    return exe


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _get_json(url: str, token: str | None = None) -> Any:
    request = urllib.request.Request(url, headers={"Accept": "application/json"})
    if token is not None:
        request.add_header("Authorization", f"Bearer {token}")
    with urllib.request.urlopen(request, timeout=10) as response:
        return json.loads(response.read().decode("utf-8"))


@dataclass(frozen=True, slots=True)
class Server:
    """A running ``ccgdialog serve``: its base URL and workspace."""

    url: str
    workspace: Path


@pytest.fixture(scope="module")
def chromium_exe() -> str:
    return _need_browser()


@pytest.fixture(scope="module")
def server(chromium_exe: str, tmp_path_factory: pytest.TempPathFactory, _session_cache: str) -> Iterator[Server]:
    """``ccgdialog serve`` on a fresh workspace (plain mode: what a dialog learns goes into it)."""
    workspace = tmp_path_factory.mktemp("web-browser") / "ws"
    port = _free_port()
    env = dict(os.environ, CCGDIALOG_WORKSPACE=str(workspace), XDG_CACHE_HOME=_session_cache,
               CCGDIALOG_PROGRESS="none", PYTHONUNBUFFERED="1")
    log = workspace.parent / "serve.log"
    with log.open("w") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(workspace), "--port", str(port),
             "--admin-token", ADMIN_TOKEN],
            stdout=out, stderr=subprocess.STDOUT, env=env,
        )
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            if process.poll() is not None:
                pytest.fail(f"ccgdialog serve exited with status {process.returncode}:\n{log.read_text()}")
            try:
                if _get_json(url + "/api/health").get("ok") is True:
                    break
            except (urllib.error.URLError, OSError, ValueError):
                pass
            if time.monotonic() > deadline:
                pytest.fail(f"ccgdialog serve did not answer /api/health within 60 s:\n{log.read_text()}")
            time.sleep(0.2)
        yield Server(url, workspace)
    finally:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait(timeout=10)


@pytest.fixture(scope="module")
def driver(chromium_exe: str) -> Iterator[Any]:
    """Playwright, started once for the module (it cannot be started twice in one thread)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        yield p


@pytest.fixture(scope="module")
def browser(chromium_exe: str, driver: Any) -> Iterator[Any]:
    browser = driver.chromium.launch(executable_path=chromium_exe, args=CHROMIUM_ARGS)
    try:
        yield browser
    finally:
        browser.close()


@dataclass
class Watched:
    """A page with what it requested and what its console said."""

    page: Any
    requests: list[str]
    console_errors: list[str]


@pytest.fixture()
def watched(browser: Any) -> Iterator[Watched]:
    context = browser.new_context(viewport={"width": 1200, "height": 800}, locale="en-US")
    page = context.new_page()
    page.set_default_timeout(TURN_TIMEOUT_MS)
    requests: list[str] = []
    errors: list[str] = []
    page.on("request", lambda r: requests.append(r.url))
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
    try:
        yield Watched(page, requests, errors)
    finally:
        context.close()


def _robot_lines(page: Any) -> list[str]:
    return [str(t) for t in page.locator("#transcript li.robot .said").all_text_contents()]


def _wait_for_robot_line(page: Any, count: int) -> str:
    """Wait until the transcript holds more than ``count`` robot lines; the newest one."""
    page.wait_for_function(
        "n => document.querySelectorAll('#transcript li.robot').length > n", arg=count, timeout=TURN_TIMEOUT_MS
    )
    return _robot_lines(page)[-1]


def _answer(robot: str) -> str:
    """What a person who wants coffee brought to Nate says to the robot's line."""
    line = robot.lower()
    if "write their name" in line or "could not use that as a name" in line:
        return "Nate"
    if "write its name" in line:
        pytest.fail(f"the robot asked for an unknown item's name, but coffee is known: {robot!r}")
    if "is that right?" in line:
        return "yes" if "coffee" in line and "nate" in line else "no"
    if "what item" in line or "which item" in line:
        return "coffee"
    if "who should i bring" in line or "which person" in line:
        return "Nate"
    if "what can i do for you" in line:
        return "a delivery"
    if "do you want me to deliver" in line:
        return "yes" if "coffee" in line else "no"
    if line.startswith("is this") or " is this " in line:
        return "yes" if "nate" in line else "no"
    if "do you want a" in line:
        return "yes" if "delivery" in line else "no"
    if "should i" in line or "do you mean" in line:
        return "no"  # a guidance, a navigation or a room: not what this person wants
    return "Please bring a coffee to Nate."  # the opening, a reword, anything else


def _focused(page: Any) -> dict[str, Any]:
    return dict(page.evaluate(
        "() => { const e = document.activeElement;"
        " return {id: e.id, name: e.getAttribute('name'), type: e.getAttribute('type'),"
        " inSurvey: Boolean(e.closest('#survey'))}; }"
    ))


def _choose_radio(page: Any, value: int) -> None:
    """With a radio group's first option focused: Space checks it, each ArrowRight the next one."""
    page.keyboard.press("Space")
    for _ in range(value):
        page.keyboard.press("ArrowRight")


SURVEY = {"q1": 3, "q2": 4, "q3": 1, "q4": 3}

# Records every aria-busy value of the transcript and every status text while turns run.
BUSY_RECORDER = """() => {
  window.__busy = {ariaBusy: [], status: []};
  const transcript = document.getElementById('transcript');
  const status = document.getElementById('status');
  new MutationObserver(() => window.__busy.ariaBusy.push(transcript.getAttribute('aria-busy')))
    .observe(transcript, {attributes: true, attributeFilter: ['aria-busy']});
  new MutationObserver(() => window.__busy.status.push(status.textContent))
    .observe(status, {childList: true, characterData: true, subtree: true});
}"""


def test_keyboard_dialog_teaches_nate_and_stores_the_survey(server: Server, watched: Watched) -> None:
    """Typing and Enter only: a whole dialog teaches the robot Nate (the page busy while a turn runs,
    the focus back in the input after each line, on the survey's first question at the end); the
    survey, filled by keyboard, is stored with the session's confirmed request and learned entity;
    Nate is in the KB; the page asked nothing of any host but the server and logged no console error."""
    page = watched.page
    page.goto(server.url + "/")
    robot = _wait_for_robot_line(page, 0)
    assert _focused(page)["id"] == "chat-input", "the input has the focus once the robot has spoken"
    page.evaluate(BUSY_RECORDER)

    shot = os.environ.get("CCGDIALOG_WEB_SCREENSHOT")
    said: list[tuple[str, str]] = []
    for _ in range(MAX_TURNS):
        user = _answer(robot)
        said.append((robot, user))
        page.keyboard.type(user)
        page.keyboard.press("Enter")
        robot = _wait_for_robot_line(page, len(said))
        if shot and "now i know nate" in robot.lower():
            page.screenshot(path=shot)
        if page.locator("#survey").is_visible():
            break
        assert _focused(page)["id"] == "chat-input", f"focus after the robot's line {robot!r}"
    else:
        pytest.fail(f"no end of the dialog in {MAX_TURNS} turns: {said}")
    transcript = "\n".join(f"robot: {r}\nyou: {u}" for r, u in said) + f"\nrobot: {robot}"
    assert any("now i know nate" in r.lower() for r in _robot_lines(page)), transcript

    busy = page.evaluate("() => window.__busy")
    assert "true" in busy["ariaBusy"] and any("thinking" in t for t in busy["status"]), busy
    assert page.get_attribute("#transcript", "aria-busy") == "false"

    focus = _focused(page)
    assert focus["inSurvey"] and focus["name"] == "q1", f"focus on the survey's first question, not {focus}"
    assert page.locator("#chat-input").is_disabled(), "no more turns once the dialog is done"

    # The survey by keyboard: each radio group is one Tab stop; the arrows choose within it.
    for n, question in enumerate(SURVEY, start=1):
        if n > 1:
            page.keyboard.press("Tab")
        assert _focused(page)["name"] == question
        _choose_radio(page, SURVEY[question])
    page.keyboard.press("Tab")
    assert _focused(page)["id"] == "intended-item"
    page.keyboard.type("coffee")
    page.keyboard.press("Tab")
    assert _focused(page)["id"] == "intended-recipient"
    page.keyboard.type("Nate")  # the cards are read again after the dialog: the KB now knows Nate
    assert page.locator("#intended-item").input_value() == "coffee"
    assert page.locator("#intended-recipient").input_value() == "nate"
    page.keyboard.press("Tab")
    assert _focused(page)["id"] == "survey-submit"
    page.keyboard.press("Enter")
    page.locator("#finish").wait_for(state="visible")
    assert "stored" in (page.text_content("#finish-text") or "")
    assert page.locator("#survey").is_hidden()

    export = _get_json(server.url + "/api/admin/export", token=ADMIN_TOKEN)
    assert len(export["surveys"]) == 1, export["surveys"]  # the other tests' dialogs take no survey
    [session] = [s for s in export["sessions"] if s["id"] == export["surveys"][0]["session"]]
    assert session["done"] and session["confirmed"], session
    assert session["request"] == {"task": "delivery", "item": "coffee", "recipient": "nate"}, session
    assert {(e["kind"], e["identifier"]) for e in session["learned"]} == {("recipient", "nate")}, session
    assert session["turns"] == len(said), (session, transcript)
    stored = [{k: s[k] for k in (*SURVEY, "intended_item", "intended_recipient", "session")} for s in export["surveys"]]
    assert stored == [{**SURVEY, "intended_item": "coffee", "intended_recipient": "nate", "session": session["id"]}]

    # The same row in the SQLite file itself, read without the server's code.
    db = sqlite3.connect(server.workspace / "study" / "study.sqlite3")
    try:
        row = db.execute("SELECT q1, q2, q3, q4, intended_item, intended_recipient FROM surveys").fetchall()
    finally:
        db.close()
    assert row == [(3, 4, 1, 3, "coffee", "nate")]

    from kb import KnowledgeBase

    knowledge = KnowledgeBase(server.workspace)
    assert "nate" in knowledge.recipients()
    assert knowledge.surface("nate") == "Nate"

    hosts = {urlsplit(u).hostname for u in watched.requests if not u.startswith("data:")}
    assert hosts == {"127.0.0.1"}, watched.requests
    assert watched.console_errors == []


def test_page_names_its_controls_for_screen_readers(server: Server, watched: Watched) -> None:
    """The page declares its language, the chat input and send button have accessible names, robot
    lines go to a polite live region, and each survey question is a fieldset with a legend."""
    page = watched.page
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    assert page.get_attribute("html", "lang") == "en"
    assert page.get_by_role("textbox", name=INPUT_LABEL).get_attribute("id") == "chat-input"
    assert page.get_by_role("button", name="Send").is_visible()
    live = page.locator("[aria-live=polite]")
    assert live.count() >= 1
    page.wait_for_function("() => document.getElementById('robot-live').textContent.includes('Robot:')")
    assert page.get_attribute("#transcript", "aria-busy") == "false"
    study = _get_json(server.url + "/api/study")
    assert page.locator("#survey fieldset").count() == len(study["questions"]) == 4
    legends = page.locator("#survey fieldset legend").all_text_contents()
    assert [q in legend for q, legend in zip(study["questions"], legends)] == [True] * 4
    assert page.locator("#survey fieldset").first.locator("input[type=radio]").count() == 5


def test_cards_show_names_only(server: Server, watched: Watched) -> None:
    """Every item and person of GET /api/study is a card with its name, sorted by name, and nothing
    on the page says which ones the robot knows."""
    page = watched.page
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    cards = _get_json(server.url + "/api/study")["cards"]
    for list_id, kind in (("#items", "items"), ("#people", "people")):
        names = [str(n) for n in page.locator(f"{list_id} .card .name").all_text_contents()]
        assert sorted(names) == sorted(c["name"] for c in cards[kind])
        assert names == sorted(names, key=str.casefold), "sorted by name, not in the server's order"
    assert page.locator("[data-known], .known, .unknown").count() == 0
    assert "known" not in page.inner_text("body").lower()


def test_an_api_error_is_shown_and_the_typed_text_kept(server: Server, watched: Watched) -> None:
    """A line over the limit is refused in the robot's plain words in an alert and not shown as sent
    (the page once showed it, with the validator's "String should have at most 400 characters"); the
    text stays in the input with the focus, and a line with markup appears as text, not as HTML."""
    page = watched.page
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    long_line = "coffee " * 2000
    page.fill("#chat-input", long_line)
    page.keyboard.press("Enter")
    page.wait_for_function("() => document.getElementById('error').textContent.length > 0")
    alert = page.text_content("#error") or ""
    assert page.get_attribute("#error", "role") == "alert"
    assert "status" not in alert.lower(), f"the API's own message, not a generic one: {alert!r}"
    assert page.input_value("#chat-input") == long_line.strip()
    assert _focused(page)["id"] == "chat-input"
    # refused, so not shown as sent, and said in the robot's plain words (not the validator's)
    assert page.locator("#transcript li.user").count() == 0
    assert alert == "That is too long for me: at most 400 characters, please say it in fewer words."

    page.fill("#chat-input", "<b>hello</b>")
    page.keyboard.press("Enter")
    _wait_for_robot_line(page, 1)
    assert page.locator("#transcript b").count() == 0
    assert "<b>hello</b>" in page.locator("#transcript li.user .said").all_text_contents()
    assert page.text_content("#error") == ""


def test_a_reload_takes_up_the_open_dialog(server: Server, watched: Watched) -> None:
    """Reloading the page mid-dialog shows the same transcript and goes on with the same session
    (a participant's trial is not spent on a new one)."""
    page = watched.page
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    page.keyboard.type("bring something")
    page.keyboard.press("Enter")
    _wait_for_robot_line(page, 1)
    before = page.locator("#transcript li").all_text_contents()
    count = len(_get_json(server.url + "/api/admin/sessions", token=ADMIN_TOKEN)["sessions"])
    page.reload()
    _wait_for_robot_line(page, 1)
    assert page.locator("#transcript li").all_text_contents() == before
    assert len(_get_json(server.url + "/api/admin/sessions", token=ADMIN_TOKEN)["sessions"]) == count
    assert _focused(page)["id"] == "chat-input"


def test_what_is_typed_while_the_robot_thinks_is_kept_and_sent_after_its_answer(server: Server, watched: Watched) -> None:
    """While a reply is pending (held back here) the input stays enabled and keeps the focus; a line
    sent then is queued (the status says so), goes to the server after the robot's answer, and text
    typed but not sent stays in the input: nothing the person typed is lost."""
    page = watched.page
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    held: list[Any] = []
    release = threading.Event()

    def hold(route: Any) -> None:
        if release.is_set():
            route.continue_()
        else:
            held.append(route)

    page.route("**/api/sessions/*/turns", hold)
    page.keyboard.type("Please bring a coffee to Nate.")
    page.keyboard.press("Enter")
    page.wait_for_function("() => document.getElementById('transcript').getAttribute('aria-busy') === 'true'")
    assert held and len(held) == 1
    assert page.locator("#chat-input").is_enabled() and page.locator("#chat-input").is_editable()
    assert _focused(page)["id"] == "chat-input"

    page.keyboard.type("it is for Nate")
    page.keyboard.press("Enter")  # queued, not lost
    assert page.input_value("#chat-input") == ""
    assert "it is for Nate" in (page.text_content("#status") or "")
    page.keyboard.type("and thanks")  # typed, not sent
    assert len(held) == 1, "nothing more is sent while the first reply is pending"

    release.set()
    held[0].continue_()
    _wait_for_robot_line(page, 2)  # the answer to the first line, then to the queued one
    users = [str(t) for t in page.locator("#transcript li.user .said").all_text_contents()]
    assert users == ["Please bring a coffee to Nate.", "it is for Nate"]
    assert page.input_value("#chat-input") == "and thanks"
    assert page.get_attribute("#transcript", "aria-busy") == "false"
    assert "it is for Nate" not in (page.text_content("#status") or "")
    turns = _get_json(server.url + "/api/admin/sessions", token=ADMIN_TOKEN)
    assert watched.console_errors == [], turns


# ----------------------------------------------------------------------------- speaking


def _need_voice() -> None:
    """Skip (fail under CCGDIALOG_REQUIRE_VOICE=1) unless espeak-ng speaks and the server can hear."""
    from dialog.speech import espeak_available
    from dialog.web.audio import speech_missing

    missing = [m for m in (None if espeak_available() else "espeak-ng is not installed (apt-get install espeak-ng)",
                           speech_missing()) if m]
    if missing:
        if os.environ.get("CCGDIALOG_REQUIRE_VOICE") == "1":
            pytest.fail(f"CCGDIALOG_REQUIRE_VOICE=1 but {'; '.join(missing)}", pytrace=False)
        pytest.skip("; ".join(missing))


def _answer_for_alice(robot: str) -> str:
    """What a person who wants coffee brought to Alice says to the robot's line."""
    line = robot.lower()
    if "write" in line and "name" in line:
        pytest.fail(f"the robot asked for a name, but coffee and Alice are known: {robot!r}")
    if "is that right?" in line:
        return "yes" if "coffee" in line and "alice" in line else "no"
    if "what item" in line or "which item" in line:
        return "coffee"
    if "who should i bring" in line or "which person" in line:
        return "Alice"
    if "do you want me to deliver" in line:
        return "yes" if "coffee" in line else "no"
    if line.startswith("is this") or " is this " in line:
        return "yes" if "alice" in line else "no"
    if "do you want a" in line:
        return "yes" if "delivery" in line else "no"
    if "should i" in line or "do you mean" in line:
        return "no"
    return "Please bring a coffee to Alice."


def _outline(page: Any) -> dict[str, str]:
    return dict(page.evaluate(
        "() => { const s = getComputedStyle(document.activeElement); return {style: s.outlineStyle, width: s.outlineWidth}; }"
    ))


def test_the_microphone_button_sends_a_spoken_request(server: Server, driver: Any, chromium_exe: str, tmp_path: Path) -> None:
    """Chromium's fake microphone plays "bring a coffee to alice" (espeak-ng, en-us at 150 words a
    minute). Reached by Tab, with its accessible name and a visible focus ring, the Speak button
    records on Enter, stops by itself after the pause, and the page sends the recording as a 16 kHz
    WAV; beside the robot's reply it shows "heard: ..." with words the workspace's lexicon reads as
    <delivery, coffee, alice>, and the spoken line is the words heard. Typed answers then lead to
    the robot's report of that request, which is confirmed and stored. No console error."""
    _need_voice()
    import lexicon
    from dialog.speech import RATE, Audio, Voice, synthesize, write_wav
    from lexicon.reading import read_meaning

    words = synthesize("bring a coffee to alice", Voice("en-us", 150))
    # half a second of silence first: the recorder starts a moment after the capture device opens
    wav = write_wav(Audio(RATE, bytes(RATE) + words.pcm + bytes(RATE)), tmp_path / "bring.wav")
    args = [*CHROMIUM_ARGS, "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream",
            f"--use-file-for-fake-audio-capture={wav}%noloop"]
    browser = driver.chromium.launch(executable_path=chromium_exe, args=args)
    try:
        context = browser.new_context(viewport={"width": 1200, "height": 800}, locale="en-US", permissions=["microphone"])
        page = context.new_page()
        page.set_default_timeout(TURN_TIMEOUT_MS)
        errors: list[str] = []
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
        page.goto(server.url + "/")
        _wait_for_robot_line(page, 0)
        speak = page.get_by_role("button", name="Speak to the robot")
        speak.wait_for(state="visible")
        assert speak.is_enabled() and page.locator("#speak-note").is_hidden()

        assert _focused(page)["id"] == "chat-input"
        page.keyboard.press("Tab")
        page.keyboard.press("Tab")
        assert _focused(page)["id"] == "speak", "the Speak button is reached by keyboard, after Send"
        assert _outline(page) == {"style": "solid", "width": "3px"}, "a visible focus ring"
        page.keyboard.press("Enter")
        page.wait_for_function("() => document.getElementById('speak').textContent === 'Stop'")
        assert page.get_by_role("button", name="Stop recording and send what you said").is_visible()
        robot = _wait_for_robot_line(page, 1)

        heard = page.locator("#transcript li.robot").last.locator(".heard").text_content() or ""
        assert heard.startswith("heard: ") and " (confidence " in heard, heard
        text = heard[len("heard: "):].rsplit(" (confidence ", 1)[0]
        best = lexicon.workspace_grammar(server.workspace).parse(text).best
        assert best is not None, heard
        m = read_meaning(best.semantics)
        assert (m.task, m.item, m.recipient) == ("delivery", "coffee", "alice"), heard
        users = [str(t) for t in page.locator("#transcript li.user .said").all_text_contents()]
        assert users == [text]
        assert _focused(page)["id"] == "speak", "the focus back on the button for the next spoken line"
        assert page.text_content("#speak") == "Speak"

        said = [(robot, text)]
        for _ in range(MAX_TURNS):
            if page.locator("#survey").is_visible():
                break
            answer = _answer_for_alice(robot)
            said.append((robot, answer))
            page.fill("#chat-input", answer)
            page.keyboard.press("Enter")
            robot = _wait_for_robot_line(page, len(said))
        else:
            pytest.fail(f"no end of the dialog in {MAX_TURNS} turns: {said}")
        reports = [r for r in _robot_lines(page) if "is that right?" in r.lower()]
        assert reports and "coffee" in reports[-1].lower() and "alice" in reports[-1].lower(), said
        sessions = _get_json(server.url + "/api/admin/sessions", token=ADMIN_TOKEN)["sessions"]
        done = [s for s in sessions if s["request"] == {"task": "delivery", "item": "coffee", "recipient": "alice"}]
        assert done and done[-1]["confirmed"], sessions
        assert errors == []
    finally:
        browser.close()


def test_without_a_microphone_the_page_says_to_type(server: Server, watched: Watched) -> None:
    """A browser without ``navigator.mediaDevices`` gets no Speak button but a line saying it cannot
    record and to type; typing still works."""
    page = watched.page
    page.add_init_script("delete Navigator.prototype.mediaDevices;")
    page.goto(server.url + "/")
    _wait_for_robot_line(page, 0)
    assert page.locator("#speak").is_hidden()
    if _get_json(server.url + "/api/study")["speech"]["enabled"]:
        assert page.text_content("#speak-note") == "This browser cannot record sound here; please type instead."
        assert page.locator("#speak-note").is_visible()
    page.keyboard.type("bring a coffee to alice")
    page.keyboard.press("Enter")
    _wait_for_robot_line(page, 1)
    assert watched.console_errors == []
