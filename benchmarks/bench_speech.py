"""Spoken commands: the development set synthesized, recognized and parsed, clean and in noise.

Every command of ``tests/data/commands.tsv`` is spoken by espeak-ng in each voice, recognized by
the :class:`dialog.speech.Recognizer` of the shipped lexicon (its language model made from the
lexicon and the sentence frames, not from this set), and the best hypothesis is parsed. For clean
speech and with white noise at 20 dB and 10 dB signal-to-noise ratio (drawn from a seeded
generator), the table prints

* WER: word error rate of the best hypothesis against the command's tokens (the parser's tokens,
  so "ellen's" is "ellen s"), edits over reference words, summed over the set;
* exact: the share of commands whose best hypothesis, after the n-best is rescored by parse
  (:func:`dialog.speech.rescore.rescore`), parses to the request written beside it (task, item,
  recipient, compared as ``tests/test_lexicon_commands.py`` does), beside the typed accuracy, the
  same comparison on the typed command; *first* is the same for the recognizer's own first
  hypothesis, before rescoring, and *conf* the mean confidence of the best after rescoring;
* n-best: the share where some hypothesis of the n-best list parses to it;
* RTF: decoding time over audio time (below 1 is faster than real time), per worker process.

    python benchmarks/bench_speech.py                     # every command, 3 voices, 2 processes
    python benchmarks/bench_speech.py --every 3 --json    # every third command

Needs espeak-ng (Debian) and pocketsphinx (the voice extra).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np

DATA = Path(__file__).resolve().parent.parent / "tests" / "data" / "commands.tsv"
VOICES = ("en-us@150", "en-us+klatt2@160", "en-us+klatt3@135")
CONDITIONS = (("clean", None), ("20 dB", 20.0), ("10 dB", 10.0))


def read_rows(path: Path = DATA) -> list[tuple[str, tuple[str, str, str]]]:
    """The (command, (task, item, recipient)) rows of the development set."""
    lines = [line for line in path.read_text(encoding="utf-8").splitlines() if line.strip() and not line.startswith("#")]
    if lines[0].split("\t") != ["text", "task", "item", "recipient"]:
        raise ValueError(f"{path}: expected the header text, task, item, recipient, found {lines[0]!r}")
    rows = []
    for line in lines[1:]:
        text, task, item, recipient = line.split("\t")
        rows.append((text, (task, item, recipient)))
    return rows


def request(grammar: Any, text: str) -> tuple[str, str, str] | None:
    """The request the best reading of ``text`` asks for, as the typed development-set test reads it."""
    from lexicon.reading import read_meaning

    result = grammar.parse(text)
    if result.best is None:
        return None
    m = read_meaning(result.best.semantics)
    return (m.task or "-", m.item or "-", m.recipient or ("me" if m.speaker else "-"))


def edits(reference: Sequence[str], hypothesis: Sequence[str]) -> int:
    """The word-level Levenshtein distance (substitutions, insertions, deletions each 1).

    >>> edits("bring a coffee".split(), "bring coffee".split())
    1
    """
    previous = list(range(len(hypothesis) + 1))
    for i, r in enumerate(reference, start=1):
        current = [i]
        for j, h in enumerate(hypothesis, start=1):
            current.append(min(previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (r != h)))
        previous = current
    return previous[-1]


_STATE: dict[str, Any] = {}


def _init(workspace: str, options: dict[str, Any]) -> None:
    import lexicon
    from dialog.speech import Recognizer

    grammar = lexicon.load_default()
    _STATE["grammar"] = grammar
    _STATE["use_grammar"] = options.pop("use_grammar", True)
    _STATE["recognizer"] = Recognizer.for_workspace(grammar, workspace, **options)


def _job(job: tuple[int, str, str, tuple[str, str, str], int, tuple[str, ...]]) -> list[dict[str, Any]]:
    from dialog.speech import Voice, add_noise, synthesize
    from dialog.speech.listen import hear_with_grammar
    from dialog.speech.rescore import rescore

    index, voice, text, expected, seed, wanted = job
    name, speed = voice.rsplit("@", 1)
    grammar, recognizer = _STATE["grammar"], _STATE["recognizer"]
    clean = synthesize(text, Voice(name, int(speed)))
    reference = list(grammar.parse(text).tokens)
    out = []
    for k, (condition, snr) in enumerate(CONDITIONS):
        if condition not in wanted:
            continue
        audio = clean if snr is None else add_noise(clean, snr, np.random.default_rng([seed, index, VOICES.index(voice) if voice in VOICES else 99, k]))
        raw = recognizer.recognize(audio)
        heard = rescore(raw, grammar)
        if _STATE["use_grammar"]:
            heard = hear_with_grammar(recognizer, audio, heard, grammar)
        best = heard.best.text if heard.best else ""
        readings = [request(grammar, h.text) for h in heard.hypotheses]
        first = request(grammar, raw.best.text) if raw.best else None
        out.append({
            "row": index, "voice": voice, "condition": condition, "text": text, "heard": best,
            "errors": edits(reference, best.split()), "words": len(reference),
            "exact": bool(readings) and readings[0] == expected, "nbest": expected in readings,
            "unrescored": first == expected, "confidence": heard.best.confidence if heard.best else 0.0,
            "audio": heard.audio_seconds, "decode": heard.decode_seconds, "model": heard.model,
        })
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Run the benchmark; print the table (or ``--json``)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--every", type=int, default=1, help="take every N-th command (default: all)")
    parser.add_argument("--offset", type=int, default=0, help="start at this command (with --every: another subset)")
    parser.add_argument("--voices", nargs="+", default=list(VOICES), help="espeak-ng voices as NAME@WPM")
    parser.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the noise")
    parser.add_argument("--conditions", nargs="+", choices=[c for c, _ in CONDITIONS], default=[c for c, _ in CONDITIONS],
                        help="which of clean, '20 dB' and '10 dB' to run (default: all three)")
    parser.add_argument("--nbest", type=int, default=10, help="hypotheses the recognizer keeps (default 10)")
    parser.add_argument("--no-grammar", action="store_true",
                        help="no second pass with the frames' grammar where no hypothesis is a whole request")
    parser.add_argument("--json", action="store_true")
    parser.add_argument("--errors", type=Path, help="write every misrecognized command here (JSON lines)")
    args = parser.parse_args(argv)

    import lexicon
    from tqdm import tqdm

    from dialog.speech import prepare

    rows = read_rows()[args.offset :: args.every]
    grammar = lexicon.load_default()
    typed = sum(request(grammar, text) == expected for text, expected in rows) / len(rows)
    results: list[dict[str, Any]] = []
    with tempfile.TemporaryDirectory() as workspace:
        prepare(grammar, workspace)  # once, before the workers read it
        jobs = [(i, v, text, expected, args.seed, tuple(args.conditions)) for v in args.voices for i, (text, expected) in enumerate(rows)]
        with ProcessPoolExecutor(args.jobs, initializer=_init, initargs=(workspace, {"nbest": args.nbest, "use_grammar": not args.no_grammar})) as pool:
            for chunk in tqdm(pool.map(_job, jobs, chunksize=4), total=len(jobs), desc="speech", file=sys.stderr):
                results.extend(chunk)
    table = []
    for condition, _ in CONDITIONS:
        if condition not in args.conditions:
            continue
        for voice in [*args.voices, "all"]:
            part = [r for r in results if r["condition"] == condition and voice in ("all", r["voice"])]
            table.append({
                "condition": condition, "voice": voice, "commands": len(part),
                "wer": sum(r["errors"] for r in part) / sum(r["words"] for r in part),
                "exact": sum(r["exact"] for r in part) / len(part),
                "nbest": sum(r["nbest"] for r in part) / len(part),
                "unrescored": sum(r["unrescored"] for r in part) / len(part),
                "confidence": sum(r["confidence"] for r in part) / len(part),
                "typed": typed,
                "rtf": sum(r["decode"] for r in part) / sum(r["audio"] for r in part),
            })
    if args.errors:
        args.errors.write_text("".join(json.dumps(r) + "\n" for r in results if not r["exact"]), encoding="utf-8")
    if args.json:
        print(json.dumps({"commands": len(rows), "table": table}, indent=2))
        return 0
    print(f"{len(rows)} commands of {DATA.name}, typed accuracy {typed:.1%}")
    print(f"{'condition':<9} {'voice':<18} {'WER':>6} {'first':>7} {'exact':>7} {'n-best':>7} {'conf':>6} {'typed':>7} {'RTF':>6}")
    for t in table:
        print(f"{t['condition']:<9} {t['voice']:<18} {t['wer']:>6.1%} {t['unrescored']:>7.1%} {t['exact']:>7.1%} {t['nbest']:>7.1%} "
              f"{t['confidence']:>6.2f} {t['typed']:>7.1%} {t['rtf']:>6.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
