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
* ECE: the expected calibration error of *conf* (ten equal-width bins; 0 when a confidence of p
  is right a share p of the time);
* RTF: decoding time over audio time (below 1 is faster than real time), per worker process,
  the grammar's second pass included; it grows with the machine's load (printed below the table),
  so *CPU* gives the processor time of recognition and rescoring over audio time, which does not.

    python benchmarks/bench_speech.py --every 6 --offset 3 --dump held.jsonl   # and its raw n-best
    python benchmarks/bench_speech.py --fit dev2.jsonl dev4.jsonl --measure held.jsonl

``--fit`` replays dumped n-bests at other temperatures of the confidences (the same rescoring and
grammar pass), takes the one with the least log loss on the development dumps, and prints the
measured dumps' exact share, mean confidence and ECE at the default temperature and at that one.

    python benchmarks/bench_speech.py                     # every command, 3 voices, 2 processes
    python benchmarks/bench_speech.py --every 3 --json    # every third command

Needs espeak-ng (Debian) and pocketsphinx (the voice extra).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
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


def calibration_error(confidences: Sequence[float], correct: Sequence[bool], bins: int = 10) -> float:
    """Expected calibration error: the confidences cut into ``bins`` equal-width bins, the mean over
    bins, weighted by their share of the utterances, of |accuracy - mean confidence|.

    >>> round(calibration_error([0.9, 0.9, 0.2, 0.2], [True, False, False, False]), 3)
    0.3
    """
    if len(confidences) != len(correct) or not confidences:
        raise ValueError("expected as many confidences as outcomes, and at least one")
    total = 0.0
    for b in range(bins):
        inside = [i for i, c in enumerate(confidences) if min(int(c * bins), bins - 1) == b]
        if inside:
            accuracy = sum(correct[i] for i in inside) / len(inside)
            mean = sum(confidences[i] for i in inside) / len(inside)
            total += len(inside) / len(confidences) * abs(accuracy - mean)
    return total


class _CachedParses:
    """A grammar whose parses are remembered by text: a replay parses the same hypotheses at every
    temperature."""

    def __init__(self, grammar: Any) -> None:
        self._grammar = grammar
        self._parses: dict[str, Any] = {}

    def parse(self, text: str) -> Any:
        if text not in self._parses:
            self._parses[text] = self._grammar.parse(text)
        return self._parses[text]


def replay(record: dict[str, Any], grammar: Any, temperature: float) -> tuple[float, bool]:
    """The best hypothesis's confidence, and whether it reads as the request, had the recognizer's
    confidences been at ``temperature``: the record's raw n-best (``--dump``) through the same
    rescoring and grammar pass as :func:`_job`. The grammar's sentence is there only where the
    run decoded it (where its best was no whole request); elsewhere it cannot be taken."""
    from dialog.speech import Hypothesis, Recognition
    from dialog.speech.recognizer import posteriors
    from dialog.speech.rescore import parse_rank, rescore, with_grammar

    texts = [t for t, _ in record["raw"]]
    shares = posteriors([score for _, score in record["raw"]], temperature)
    raw = Recognition(tuple(Hypothesis(t, c, sc) for t, c, (_, sc) in zip(texts, shares, record["raw"])), record["raw_model"], record["audio"], 0.0)
    heard = rescore(raw, grammar)
    if record["framed"] and (heard.best is None or parse_rank(grammar, heard.best.text) < 3):
        heard = with_grammar(heard, Recognition((Hypothesis(record["framed"], 1.0),), "grammar", record["audio"], 0.0), grammar)
    if heard.best is None:
        return 0.0, False
    return heard.best.confidence, request(grammar, heard.best.text) == tuple(record["expected"])


#: Names spelled by --spelling: none is in the shipped lexicon, so none can be heard whole.
NAMES = ("nate", "ines", "greta", "omar", "priya", "zoe", "liam", "kofi")


def spelling(names: Sequence[str], voices: Sequence[str], workspace: str) -> list[dict[str, Any]]:
    """Each name spelled at the name prompt ("N, A, T, E.", and "nate. N, A, T, E.") in each voice,
    heard by the name prompt's :class:`dialog.speech.listen.Listener`: the letters read letter by
    letter (*pieces*) and, as before that, from the whole utterance's best hypothesis (*whole*)."""
    import lexicon
    from tqdm import tqdm

    from dialog.speech import Voice, synthesize
    from dialog.speech.listen import Listener, spelled_name

    grammar = lexicon.load_default()
    listener = Listener(workspace)
    out = []
    for name, voice in tqdm([(n, v) for n in names for v in voices], desc="spelling", file=sys.stderr):
        letters = ", ".join(c.upper() for c in name) + "."
        spoken, speed = voice.rsplit("@", 1)
        for form, text in (("letters", letters), ("name, letters", f"{name}. {letters}")):
            audio = synthesize(text, Voice(spoken, int(speed)))
            whole = listener.recognizer(grammar, "name").recognize(audio).best
            heard = listener.hear(grammar, audio, prompt="name")
            out.append({"name": name, "voice": voice, "form": form, "pieces": heard.spelled,
                        "whole": spelled_name(whole.text) if whole is not None else None})
    return out


#: The temperatures --fit tries.
TEMPERATURES = (0.005, 0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0)


def fit(development: Sequence[dict[str, Any]], measured: Sequence[dict[str, Any]], grammar: Any) -> dict[str, Any]:
    """The temperature of :data:`TEMPERATURES` with the least log loss of "the best reads as the
    request" on the ``development`` records, and the calibration error and exact share of the
    ``measured`` records, per condition, at the recognizer's default temperature and at that one."""
    import math

    from dialog.speech.recognizer import TEMPERATURE

    cached = _CachedParses(grammar)

    def loss(records: Sequence[dict[str, Any]], temperature: float) -> float:
        total = 0.0
        for r in records:
            c, right = replay(r, cached, temperature)
            c = min(max(c, 1e-6), 1 - 1e-6)
            total -= math.log(c if right else 1 - c)
        return total / len(records)

    losses = {t: loss(development, t) for t in TEMPERATURES}
    best = min(losses, key=lambda t: losses[t])
    rows = []
    for condition in sorted({r["condition"] for r in measured}, key=[c for c, _ in CONDITIONS].index):
        part = [r for r in measured if r["condition"] == condition]
        row: dict[str, Any] = {"condition": condition, "utterances": len(part)}
        for name, t in (("default", TEMPERATURE), ("fitted", best)):
            out = [replay(r, cached, t) for r in part]
            row[name] = {
                "temperature": t, "exact": sum(ok for _, ok in out) / len(out),
                "confidence": sum(c for c, _ in out) / len(out),
                "ece": calibration_error([c for c, _ in out], [ok for _, ok in out]),
            }
        rows.append(row)
    return {"losses": losses, "temperature": best, "table": rows}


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
    from dialog.speech.rescore import parse_rank, rescore, with_grammar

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
        cpu = time.process_time()
        raw = recognizer.recognize(audio)
        heard = rescore(raw, grammar)
        framed = None  # what the frames' grammar heard, where it was asked
        if _STATE["use_grammar"] and (heard.best is None or parse_rank(grammar, heard.best.text) < 3):
            framed = recognizer.recognize_grammar(audio)
            heard = with_grammar(heard, framed, grammar)
        cpu = time.process_time() - cpu
        best = heard.best.text if heard.best else ""
        readings = [request(grammar, h.text) for h in heard.hypotheses]
        first = request(grammar, raw.best.text) if raw.best else None
        out.append({
            "row": index, "voice": voice, "condition": condition, "text": text, "heard": best,
            "errors": edits(reference, best.split()), "words": len(reference),
            "exact": bool(readings) and readings[0] == expected, "nbest": expected in readings,
            "unrescored": first == expected, "confidence": heard.best.confidence if heard.best else 0.0,
            "audio": heard.audio_seconds, "model": heard.model,
            "decode": raw.decode_seconds + (framed.decode_seconds if framed is not None else 0.0), "cpu": cpu,
            "expected": list(expected), "raw": [[h.text, h.score] for h in raw.hypotheses], "raw_model": raw.model,
            "framed": framed.best.text if framed is not None and framed.best is not None else None,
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
    parser.add_argument("--dump", type=Path, help="write every utterance here, with its raw n-best (JSON lines; for --fit)")
    parser.add_argument("--spelling", nargs="*", metavar="NAME",
                        help="measure spelling at the name prompt instead (default names: " + ", ".join(NAMES) + ")")
    parser.add_argument("--fit", type=Path, nargs="+", metavar="DUMP",
                        help="fit the confidences' temperature on these dumps (development subsets) instead of recognizing")
    parser.add_argument("--measure", type=Path, nargs="+", metavar="DUMP",
                        help="with --fit: the dumps whose calibration error to report before and after (default: the --fit ones)")
    args = parser.parse_args(argv)

    import lexicon
    from tqdm import tqdm

    from dialog.speech import prepare

    grammar = lexicon.load_default()
    if args.spelling is not None:
        with tempfile.TemporaryDirectory() as workspace:
            spelled = spelling(args.spelling or NAMES, args.voices, workspace)
        if args.json:
            print(json.dumps(spelled, indent=2))
            return 0
        print(f"{'form':<14} {'voice':<18} {'whole':>7} {'pieces':>7}")
        for form in ("letters", "name, letters"):
            for voice in [*args.voices, "all"]:
                part = [r for r in spelled if r["form"] == form and voice in ("all", r["voice"])]
                whole = sum(r["whole"] == r["name"] for r in part) / len(part)
                pieces = sum(r["pieces"] == r["name"] for r in part) / len(part)
                print(f"{form:<14} {voice:<18} {whole:>7.1%} {pieces:>7.1%}")
        return 0
    if args.fit:
        def dumped(paths: Sequence[Path]) -> list[dict[str, Any]]:
            return [json.loads(line) for p in paths for line in p.read_text(encoding="utf-8").splitlines() if line.strip()]

        fitted = fit(dumped(args.fit), dumped(args.measure or args.fit), grammar)
        if args.json:
            print(json.dumps(fitted, indent=2))
            return 0
        print("log loss on the development dumps: " + ", ".join(f"T={t}: {v:.3f}" for t, v in fitted["losses"].items()))
        print(f"fitted temperature {fitted['temperature']}")
        print(f"{'condition':<9} {'T':>6} {'exact':>7} {'conf':>6} {'ECE':>6}   {'T':>6} {'exact':>7} {'conf':>6} {'ECE':>6}")
        for row in fitted["table"]:
            d, f = row["default"], row["fitted"]
            print(f"{row['condition']:<9} {d['temperature']:>6} {d['exact']:>7.1%} {d['confidence']:>6.2f} {d['ece']:>6.3f}   "
                  f"{f['temperature']:>6} {f['exact']:>7.1%} {f['confidence']:>6.2f} {f['ece']:>6.3f}")
        return 0
    rows = read_rows()[args.offset :: args.every]
    typed = sum(request(grammar, text) == expected for text, expected in rows) / len(rows)
    load = os.getloadavg()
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
                "ece": calibration_error([r["confidence"] for r in part], [r["exact"] for r in part]),
                "typed": typed,
                "rtf": sum(r["decode"] for r in part) / sum(r["audio"] for r in part),
                "cpu_rtf": sum(r.get("cpu", 0.0) for r in part) / sum(r["audio"] for r in part),
            })
    if args.errors:
        args.errors.write_text("".join(json.dumps(r) + "\n" for r in results if not r["exact"]), encoding="utf-8")
    if args.dump:
        args.dump.write_text("".join(json.dumps(r) + "\n" for r in results), encoding="utf-8")
    if args.json:
        print(json.dumps({"commands": len(rows), "table": table, "load": [load[0], os.getloadavg()[0]], "cores": os.cpu_count()}, indent=2))
        return 0
    print(f"{len(rows)} commands of {DATA.name}, typed accuracy {typed:.1%}")
    print(f"{'condition':<9} {'voice':<18} {'WER':>6} {'first':>7} {'exact':>7} {'n-best':>7} {'conf':>6} {'ECE':>6} {'typed':>7} {'RTF':>6} {'CPU':>6}")
    for t in table:
        print(f"{t['condition']:<9} {t['voice']:<18} {t['wer']:>6.1%} {t['unrescored']:>7.1%} {t['exact']:>7.1%} {t['nbest']:>7.1%} "
              f"{t['confidence']:>6.2f} {t['ece']:>6.3f} {t['typed']:>7.1%} {t['rtf']:>6.3f} {t['cpu_rtf']:>6.3f}")
    print(f"load average {load[0]:.1f} before, {os.getloadavg()[0]:.1f} after, on {os.cpu_count()} cores; "
          f"{args.jobs} worker processes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
