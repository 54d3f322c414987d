"""``ccgdialog transcribe FILE.wav [--workspace W] [--json]``: what the robot hears in a recording.

    ccgdialog transcribe bring.wav             the n-best list with confidences, and each reading
    ccgdialog transcribe bring.wav --json      the same as one JSON object

The file must be a 16 kHz mono 16-bit WAV (``sox IN -r 16000 -c 1 -b 16 OUT.wav`` converts one).
Recognition uses the language model made from the workspace's lexicon (made on first use, and again
when the lexicon has grown, in ``WORKSPACE/speech/``); each hypothesis is parsed with that lexicon
and shown with the request or answer it reads as, ranked as a dialog ranks them (rescored by
parse: :func:`dialog.speech.rescore.rescore`). Needs the ``voice`` extra (pocketsphinx).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["DESCRIPTION", "register", "transcribe"]

#: What ``ccgdialog transcribe --help`` says.
DESCRIPTION = """\
Recognize a 16 kHz mono WAV file with the workspace's speech model (made from its lexicon) and
print the n-best hypotheses with their confidences and the request each one parses to.
"""


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    """Add ``transcribe`` to the ``ccgdialog`` subcommands."""
    p = subparsers.add_parser("transcribe", help="recognize a WAV file and parse what was heard", description=DESCRIPTION)
    p.add_argument("file", type=Path, metavar="FILE.wav", help="a 16 kHz mono 16-bit WAV file")
    p.add_argument("--workspace", type=Path, default=None, help="the workspace whose lexicon is heard and parsed")
    p.add_argument("--nbest", type=int, default=5, help="how many hypotheses to show at most (default 5)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=_run)


def transcribe(path: Path, workspace: Path, *, nbest: int = 5) -> dict[str, Any]:
    """Recognize the WAV file at ``path`` with ``workspace``'s lexicon; the result as a JSON-ready dict.

    Raises:
        AudioFormatError: for a file that is no 16 kHz mono 16-bit WAV.
        SpeechToolMissing: without pocketsphinx.
    """
    import lexicon
    from dialog.speech import Recognizer, read_wav
    from dialog.speech.rescore import rescore
    from lexicon.reading import read_meaning

    audio = read_wav(path)  # before building anything: a bad file is reported at once
    grammar = lexicon.workspace_grammar(workspace)
    # ranked as the dialog ranks them: rescored by parse, a request expected
    recognition = rescore(Recognizer.for_workspace(grammar, workspace, nbest=nbest).recognize(audio), grammar)
    hypotheses = []
    for h in recognition.hypotheses:
        parsed = grammar.parse(h.text)
        meaning = read_meaning(parsed.best.semantics) if parsed.best is not None else None
        hypotheses.append({
            "text": h.text,
            "confidence": round(h.confidence, 4),
            "reading": str(meaning) if meaning is not None else None,
            "task": meaning.task if meaning else None,
            "item": meaning.item if meaning else None,
            "recipient": meaning.recipient if meaning else None,
            "answer": meaning.answer if meaning else None,
            "unknown_words": list(parsed.unknown_words),
        })
    return {
        "file": str(path),
        "model": recognition.model,
        "audio_seconds": round(recognition.audio_seconds, 3),
        "real_time_factor": round(recognition.real_time_factor, 3),
        "hypotheses": hypotheses,
    }


def _run(args: argparse.Namespace) -> int:
    if args.nbest < 1:
        raise SystemExit(f"ccgdialog transcribe: --nbest: expected 1 or more, found {args.nbest}")
    result = transcribe(args.file, args.workspace, nbest=args.nbest)
    if args.json:
        print(json.dumps(result, indent=2))
        return 0
    if not result["hypotheses"]:
        print(f"{args.file}: nothing heard")
        return 1
    print(f"{args.file}: {result['audio_seconds']} s, heard with the {result['model']} model "
          f"(real-time factor {result['real_time_factor']})")
    for i, h in enumerate(result["hypotheses"], start=1):
        reading = h["reading"] or "no reading"
        print(f"{i}. {h['confidence']:.3f}  {h['text']}  ->  {reading}")
    return 0
