"""``ccgdialog chat``: talk to the robot, or watch a scripted dialog (``--demo``).

Interactive with line editing (readline) when stdin is a terminal; otherwise
one user line per input line, so ``printf 'bring coffee to bob\\nyes\\n' |
ccgdialog chat`` runs a whole scripted dialog and prints both sides. Every turn
is written as a JSON line to ``WORKSPACE/transcripts/``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, TextIO

from lexicon import _cli_options as options

if TYPE_CHECKING:
    from dialog.agent import Agent

__all__ = ["register", "run_chat"]


def register(subparsers: Any) -> None:
    """Add the ``chat`` subcommand."""
    p = subparsers.add_parser(
        "chat",
        help="talk to the robot (dual-track POMDP dialog that learns new people and items)",
        description=(
            "Talk to the robot. It asks clarification questions until it is sure of your request "
            "and learns names it does not know. Reads lines from stdin when it is not a terminal."
        ),
    )
    p.add_argument("--workspace", type=Path, default=None, help="the robot's workspace (default: $CCGDIALOG_WORKSPACE, else the default workspace)")
    p.add_argument("--seed", type=options.seed, default=0, help="seed of the random observations for answers that do not parse")
    p.add_argument("--explain", action="store_true", help="after each turn show top beliefs, entropies, EF count (lines marked '[explain]')")
    p.add_argument(
        "--demo",
        action="store_true",
        help="run a whole dialog with a built-in scripted user who wants coffee for Nate, a person the robot does not know "
        "(in a fresh temporary workspace unless --workspace is given)",
    )
    p.add_argument("--max-turns", type=options.count, default=None, help="end the dialog after this many turns")
    p.add_argument(
        "--speaker",
        default=None,
        help="the person talking (a known person, e.g. alice), so 'get me a coffee' is a delivery to them; "
        "without it the robot asks who you are when a request is for you",
    )
    p.add_argument("--no-transcript", action="store_true", help="do not write a transcript")
    p.add_argument(
        "--policy", choices=("auto", "solve", "summary", "report"), default=None,
        help="the dialog policy: auto (by the domain's size: solved up to 100 requests, the summary policy "
             "above), solve, summary, or report (no solving); default: the workspace's agent.yaml (auto)",
    )
    p.add_argument(
        "--profile", choices=("fitted", "tuned"), default=None,
        help="the observation noise of the dialog models: fitted from transcripts (ccgdialog model fit; the "
             "workspace's, else the shipped one) or tuned (the dialog.yaml pomdp section's guessed numbers); "
             "default: the workspace's agent.yaml (noise_model)",
    )
    p.add_argument(
        "--audio-in", type=Path, nargs="+", default=None, metavar="FILE",
        help="speak to the robot from 16 kHz mono WAV files, one a turn, in order (needs the voice extra); "
             "a .txt file among them is a typed turn (the name the robot asks you to write); a name spelled "
             "at the name prompt ('N. A. T. E.') is read as its letters",
    )
    p.add_argument("--audio-out", type=Path, default=None, metavar="DIR",
                   help="also write each of the robot's lines as a WAV file in DIR (needs espeak-ng)")
    p.add_argument(
        "--voice", action="store_true",
        help="talk through the microphone and hear the robot through the speaker (needs the voice extra, "
             "PortAudio and espeak-ng); at the name prompt you write the name",
    )
    p.add_argument(
        "--listen", choices=("enter", "pause"), default="enter",
        help="with --voice, when your turn ends: enter (default; push-to-talk: speak, then press Enter, or "
             "type a line instead) or pause (when you stop speaking, found by the sound's energy)",
    )
    _progress_option(p)
    p.set_defaults(func=_handler)


def _progress_option(p: argparse.ArgumentParser) -> None:
    from dialog.pomdp.progress import PROGRESS_STYLES

    p.add_argument(
        "--progress", choices=PROGRESS_STYLES, default="auto",
        help="how to show a policy solve on stderr: a bar, plain lines (for logs) or none; "
             "auto (default): a bar when stderr is a terminal, else $CCGDIALOG_PROGRESS or none",
    )


def _handler(args: argparse.Namespace) -> int:
    if args.voice and (args.audio_in or args.demo):
        print(f"ccgdialog chat: --voice cannot be combined with {'--audio-in' if args.audio_in else '--demo'}", file=sys.stderr)
        return 2
    return run_chat(
        workspace=args.workspace,
        seed=args.seed,
        explain=args.explain,
        demo=args.demo,
        max_turns=args.max_turns,
        transcript=not args.no_transcript,
        speaker=args.speaker,
        progress=args.progress,
        params={k: v for k, v in (("policy", args.policy), ("noise_model", args.profile)) if v is not None} or None,
        recovered=getattr(args, "recovered", None),
        audio_in=args.audio_in or (),
        audio_out=args.audio_out,
        listen=args.listen if args.voice else None,
    )


def _print(out: TextIO, text: str) -> None:
    out.write(text + "\n")
    out.flush()


def run_chat(
    workspace: Path | None = None,
    seed: int = 0,
    explain: bool = False,
    demo: bool = False,
    max_turns: int | None = None,
    transcript: bool = True,
    stdin: TextIO | None = None,
    stdout: TextIO | None = None,
    stderr: TextIO | None = None,
    params: dict[str, Any] | None = None,
    speaker: str | None = None,
    progress: str = "auto",
    recovered: Any = None,
    audio_in: Sequence[Path] = (),
    audio_out: Path | None = None,
    listen: str | None = None,
) -> int:
    """Run one dialog; return 0 when it ended (a report, the turn cap, or the user's "bye"), 1 when
    the input ended first, 2 for a speaker the KB does not know.

    ``params`` are agent parameter overrides (see :func:`dialog.agent.load_agent_params`);
    ``speaker`` is the person talking (see :class:`dialog.agent.Agent`); ``progress`` is the style
    of the bar on ``stderr`` while a policy is solved (see :func:`dialog.pomdp.progress.progress_style`);
    ``recovered`` is what the command's recovery of ``workspace`` found at start (the agent then does
    not recover it again; see :class:`dialog.agent.Agent`).
    ``audio_in``: WAV files, one user turn each, recognized instead of reading lines (the heard
    words are printed, and their confidence tempers what the robot believes); ``audio_out``: a
    folder where each robot line is also written as ``NNN-robot.wav``.
    ``listen``: talk through the microphone and speaker (``chat --voice``): ``"enter"`` records
    each turn until Enter (a line typed instead is a typed turn), ``"pause"`` until the speaker
    pauses; without a microphone this returns 1 at once, saying so in one line on ``stderr``.
    """
    from dialog.experiments.demo import ScriptedUser
    from dialog.agent import Agent, AgentError
    from dialog.nlg import too_long
    from dialog.pomdp.progress import SolveBars

    inp = stdin if stdin is not None else sys.stdin
    out = stdout if stdout is not None else sys.stdout
    err = stderr if stderr is not None else sys.stderr
    # A person sees plain words: a bar without the solver's numbers (those are in --progress lines).
    bars = SolveBars(err, progress, plain=True)
    tmp: tempfile.TemporaryDirectory[str] | None = None
    if demo and workspace is None:
        tmp = tempfile.TemporaryDirectory(prefix="ccgdialog-demo-")
        workspace = Path(tmp.name)
        _print(err, f"demo workspace: {workspace} (temporary)")
    params = {**(params or {}), "transcript": transcript}
    if max_turns is not None:
        params["max_turns"] = max_turns
    interactive = not demo and inp.isatty()
    if interactive:
        try:
            import readline  # noqa: F401  (line editing and history for input())
        except ImportError:  # pragma: no cover - platform without readline
            pass
    agent: Agent | None = None
    lines_read = 0
    voice = _Voice(workspace, audio_in, audio_out, err) if audio_in or audio_out else None
    talk: _Talk | None = None
    if listen is not None:
        from dialog.speech import NoAudioDevice

        try:
            talk = _Talk(listen, err)
        except NoAudioDevice as exc:
            _print(err, f"ccgdialog chat: no microphone found: {exc}")
            return 1
        if talk.missing is not None:
            _print(err, f"ccgdialog chat: --voice needs {talk.missing}")
            return 1
    if interactive:
        _replace_bad_bytes(inp)
    previous = _stop_on_signals()
    try:
        try:
            # The re-solve after a learned name runs in the background: only the developers' plain
            # lines show it (a bar would redraw under the person's typing).
            agent = Agent(workspace, seed=seed, params=params, progress=lambda text: _print(err, f"({text})"), speaker=speaker,
                          solve_progress=bars if bars.enabled else None,
                          background_progress=bars if bars.style == "lines" else None,
                          recovered=recovered if tmp is None else None)
        except AgentError as exc:
            if speaker is None or "speaker" not in str(exc):
                raise
            _print(err, f"ccgdialog chat: {exc}")
            return 2
        user = ScriptedUser() if demo else None
        if voice is not None:
            voice.workspace = agent.workspace
            out = voice.speaking(out)
        if talk is not None:
            out = talk.speaking(out)
        _print(out, f"robot: {agent.start()}")
        if explain:
            for line in agent.explain().splitlines():
                _print(out, f"  [explain] {line}")
        while not agent.done:
            if talk is not None:

                def read(prompt: str) -> str | None:
                    nonlocal lines_read
                    if interactive:
                        try:
                            return input(prompt)
                        except EOFError:
                            return None
                    lines_read += 1
                    raw = _read_line(inp, err, lines_read)
                    return raw.rstrip("\r\n") if raw else None

                heard = talk.next(agent, read)
                if heard is None:
                    _abandon(agent, out)
                    if agent.confirmed:
                        break
                    _quietly(err, "\n(input ended before the dialog did)")
                    return 1
                if isinstance(heard, str):  # a typed turn
                    if not interactive:
                        _print(out, f"you:   {heard}")
                    response = agent.respond(heard)
                else:
                    _print(out, f"you:   {heard.text}   (heard, {heard.hypotheses[0][1]:.2f})" if heard.hypotheses else "you:   (nothing heard)")
                    response = agent.respond_heard(heard.hypotheses)
                _print(out, f"robot: {response.text}")
                continue
            if voice is not None and voice.files is not None:
                heard = voice.next(agent)
                if heard is None:
                    _abandon(agent, out)
                    if agent.confirmed:
                        break
                    _quietly(err, "(the audio files ended before the dialog did)")
                    return 1
                if isinstance(heard, str):  # a typed turn
                    _print(out, f"you:   {heard}")
                    response = agent.respond(heard)
                else:
                    _print(out, f"you:   {heard.text}   (heard, {heard.hypotheses[0][1]:.2f})" if heard.hypotheses else "you:   (nothing heard)")
                    response = agent.respond_heard(heard.hypotheses, spelled=heard.spelled is not None)
                _print(out, f"robot: {response.text}")
                continue
            if user is not None:
                assert agent.pending is not None
                line = user.answer(agent.pending)
                _print(out, f"you:   {line}")
            elif interactive:
                try:
                    line = input("you:   ")
                except EOFError:
                    _abandon(agent, out)
                    if agent.confirmed:  # only the word question was left: the request stands
                        break
                    _quietly(err, "\n(input ended before the dialog did)")
                    return 1
            else:
                lines_read += 1
                raw = _read_line(inp, err, lines_read)
                if raw == "":
                    _abandon(agent, out)
                    if agent.confirmed:  # only the word question was left: the request stands
                        break
                    _quietly(err, "(input ended before the dialog did)")
                    return 1
                line = raw.rstrip("\r\n")
                _print(out, f"you:   {line}")
            refusal = too_long(line, agent.params.max_input_chars)
            if refusal is not None:  # refused whole, not cut: the agent does not hear it
                _print(out, f"robot: {refusal}")
                continue
            response = agent.respond(line)
            _print(out, f"robot: {response.text}")
            if explain:
                _print(out, f"  [explain] heard: {response.note or '-'}")
                for a, z in response.observations:
                    _print(out, f"  [explain]   observation {z} after {a}")
                for text in agent.explain().splitlines():
                    _print(out, f"  [explain] {text}")
        _finish_background(agent, err)
        final = agent.turns[-1] if agent.turns else {}
        request = final.get("request")
        if request:
            _print(out, f"request: {request}")
        elif final.get("action") == "quit":
            _print(out, "request: none (you ended the dialog)")
        else:
            _print(out, "request: none (the dialog ended without one)")
        if request:
            _print(out, "confirmed: yes" if agent.confirmed else "confirmed: no (nothing from this dialog is kept)")
        for learned in agent.learned:
            _print(out, f"learned: {learned.kind} {learned.identifier} ({learned.surface}), word '{' '.join(learned.words)}'")
        _print_undone(agent, out)
        words = agent.turns[-1].get("words_learned") if agent.turns else None
        for statement in words or ():
            _print(out, f"learned word: {statement}")
        if agent.transcript_path is not None and tmp is None:
            _print(err, f"transcript: {agent.transcript_path}")
        return 0
    except KeyboardInterrupt:
        if agent is not None:
            _abandon(agent, out)
        _quietly(err, "\n(interrupted)")
        return 130
    finally:
        _restore_signals(previous)
        bars.close()
        if tmp is not None:
            tmp.cleanup()


class _Hearing:
    """What the spoken chats share: one listener, made at the first spoken turn, that hears with the
    agent's current lexicon and the question it asked."""

    _listener: Any = None

    def _hear(self, agent: Agent, audio: Any) -> Any:
        from dialog.speech.listen import Listener, prompt_kind

        if self._listener is None:
            self._listener = Listener(agent.workspace)
        return self._listener.hear(agent.grammar, audio, prompt=prompt_kind(agent.pending))


class _Voice(_Hearing):
    """The spoken side of a chat: the next WAV file heard with the agent's current lexicon, and the
    robot's lines written as WAV files."""

    def __init__(self, workspace: Path | None, audio_in: Sequence[Path], audio_out: Path | None, err: TextIO) -> None:
        from dialog.speech import read_wav

        self.workspace = workspace
        # every file read before the dialog starts: a bad one is reported at once, naming it; a
        # .txt file is a typed turn (the name the robot asks to be written, in a spoken dialog)
        self.files: list[Any] | None = [
            Path(f).read_text(encoding="utf-8").strip() if Path(f).suffix == ".txt" else read_wav(Path(f)) for f in audio_in
        ] if audio_in else None
        self.out_dir = audio_out
        self.err = err
        self.turn = 0
        if audio_out is not None:
            audio_out.mkdir(parents=True, exist_ok=True)

    def next(self, agent: Agent) -> Any:
        """The next file as heard for the agent's pending question (a typed turn's text as it is),
        or ``None`` after the last."""
        assert self.files is not None
        if not self.files:
            return None
        turn = self.files.pop(0)
        if isinstance(turn, str):
            return turn
        return self._hear(agent, turn)

    def speaking(self, out: TextIO) -> TextIO:
        """``out``, also speaking each ``robot:`` line into the output folder."""
        if self.out_dir is None:
            return out
        voice = self

        class Speaking:
            def write(self, text: str) -> int:
                if text.startswith("robot: "):
                    from dialog.speech import synthesize, write_wav

                    voice.turn += 1
                    write_wav(synthesize(text[len("robot: "):].strip()), voice.out_dir / f"{voice.turn:03d}-robot.wav")  # type: ignore[operator]
                return out.write(text)

            def flush(self) -> None:
                out.flush()

            def isatty(self) -> bool:
                return False

        return Speaking()  # type: ignore[return-value]


class _Talk(_Hearing):
    """The spoken side of ``chat --voice``: each turn recorded from the microphone and heard with the
    agent's current lexicon, each robot line said through the speaker (espeak-ng's voice).

    Raises:
        NoAudioDevice: without a microphone (or sounddevice, or PortAudio).
    """

    def __init__(self, listen: str, err: TextIO) -> None:
        from dialog.speech import NoAudioDevice, espeak_available, pocketsphinx_available
        from dialog.speech.microphone import Microphone, Speaker

        self.microphone = Microphone()
        self.listen = listen
        self.err = err
        #: what recognition needs and is not installed, or ``None``
        self.missing = None if pocketsphinx_available() else "the Python package pocketsphinx (pip install 'ccgdialog[voice]')"
        self.speaker: Speaker | None = None
        if not espeak_available():
            _print(err, "(espeak-ng is not installed, so the robot's lines are printed only: apt-get install espeak-ng)")
        else:
            try:
                self.speaker = Speaker()
            except NoAudioDevice as exc:
                _print(err, f"(no speaker found: {exc}; the robot's lines are printed only)")

    def next(self, agent: Agent, read: Any) -> Any:
        """The person's next turn: what the microphone heard (a :class:`dialog.speech.listen.Heard`),
        or a line typed (a ``str``: the name the robot asks to be written, or a line typed at the
        push-to-talk prompt instead of speaking); ``None`` when the input ended."""
        from dialog.manager import Augment

        if isinstance(agent.pending, Augment):  # an unknown name cannot be heard: it is written
            line = read("you:   (write the name) ")
            return None if line is None else line.strip()
        if self.listen == "enter":
            audio, line = self.microphone.record_until(lambda: read("you:   (speak, then press Enter; or type) "))
            if line is None:
                return None
            if line.strip():
                return line.strip()
        else:
            _print(self.err, "(listening: speak now)")
            audio = self.microphone.record_utterance()
        return self._hear(agent, audio)

    def speaking(self, out: TextIO) -> TextIO:
        """``out``, also saying each ``robot:`` line through the speaker (once printed)."""
        if self.speaker is None:
            return out
        speaker = self.speaker

        class Speaking:
            def write(self, text: str) -> int:
                written = out.write(text)
                if text.startswith("robot: "):
                    from dialog.speech import synthesize

                    out.flush()
                    speaker.play(synthesize(text[len("robot: "):].strip()))
                return written

            def flush(self) -> None:
                out.flush()

            def isatty(self) -> bool:
                return False

        return Speaking()  # type: ignore[return-value]


def _read_line(inp: TextIO, err: TextIO, number: int) -> str:
    """The next line of ``inp`` (``""`` at its end). Bytes that are not UTF-8 (a file in another
    encoding, a mangled paste) become U+FFFD replacement characters, with a note on ``err``, and the
    dialog goes on: the robot hears an unknown word there, as it would for a typo."""
    buffer = getattr(inp, "buffer", None)
    if buffer is None:  # a text stream of Python's own (a test's StringIO): it holds text already
        return inp.readline()
    raw = buffer.readline()
    try:
        return str(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        _print(err, f"(line {number}: not UTF-8 text (byte 0x{raw[exc.start]:02x}); read with replacement characters)")
        return str(raw.decode("utf-8", errors="replace"))


def _replace_bad_bytes(inp: TextIO) -> None:
    """Let ``input()`` read bytes that are not UTF-8 as replacement characters instead of failing."""
    reconfigure = getattr(inp, "reconfigure", None)
    if reconfigure is not None:
        try:
            reconfigure(errors="replace")
        except (ValueError, OSError):  # pragma: no cover - a stream already read from
            pass


def _finish_background(agent: Agent, err: TextIO) -> None:
    """A confirmed dialog may leave the re-solve after a learned name running: wait for it, so the
    solved policy is in the workspace's cache and the next chat on the grown KB starts at once."""
    if agent.background is None or not agent.confirmed:
        return
    names = " and ".join(learned.surface for learned in agent.learned) or "what I learned"
    _print(err, f"(keeping what I learned for dialogs with {names} ...)")
    agent.finish_background()


def _print_undone(agent: Agent, out: TextIO) -> None:
    for undone in agent.undone:
        _print(
            out,
            f"undone: {undone.kind} {undone.identifier} ({undone.surface}) removed from the KB and the lexicon "
            "again (the dialog ended unconfirmed)",
        )


def _quietly(stream: TextIO, text: str) -> None:
    """Print, unless the terminal is gone (a closed terminal's SIGHUP: writing raises EIO)."""
    try:
        _print(stream, text)
    except OSError:
        pass


def _abandon(agent: Agent, out: TextIO) -> None:
    """The person left before the dialog ended: end it as "bye" does, so nothing it taught is kept.

    First, before anything is printed to a terminal that may be gone, and with SIGTERM and SIGHUP
    ignored meanwhile (a closed terminal sends SIGHUP and then SIGTERM), so the undo runs to its end."""
    import signal

    ignored = _handle_signals(signal.SIG_IGN)
    try:
        agent.abandon()
    except BaseException as exc:  # the workspace stays as it is; say so rather than hide it
        _quietly(out, f"(could not end the dialog cleanly: {type(exc).__name__}: {exc})")
        return
    finally:
        _restore_signals(ignored)
    try:
        _print_undone(agent, out)
    except OSError:
        pass


def _handle_signals(handler: Any) -> dict[int, Any]:
    """Handle SIGTERM and SIGHUP with ``handler``; return the handlers to restore (none outside the main
    thread, where signals cannot be handled)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        return {}
    previous = {}
    for name in ("SIGTERM", "SIGHUP"):
        number = getattr(signal, name, None)
        if number is not None:
            previous[number] = signal.signal(number, handler)
    return previous


def _stop_on_signals() -> dict[int, Any]:
    """SIGTERM and SIGHUP (a closed terminal) end the chat as Ctrl-C does, so an unconfirmed dialog's
    lessons are taken back; returns the handlers to restore."""

    def stop(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    return _handle_signals(stop)


def _restore_signals(previous: dict[int, Any]) -> None:
    import signal

    for number, handler in previous.items():
        signal.signal(number, handler)
