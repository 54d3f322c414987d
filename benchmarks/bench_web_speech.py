"""Spoken turns through the web service: the development set posted as WAV files, heard and timed.

Every chosen command of ``tests/data/commands.tsv`` is spoken by espeak-ng (en-us at 150 words a
minute) and posted as the first turn of a fresh session of an in-process service
(``POST /api/sessions/{id}/turns`` as a form with the file ``audio``; FastAPI's test client), once
as a 16 kHz WAV (what the page sends) and once at 48 kHz (a browser's rate, resampled by the
server). The table prints, per rate:

* exact: the share of commands whose heard best hypothesis (the reply's ``heard.text``) parses to
  the request written beside it, compared as ``benchmarks/bench_speech.py`` compares it (its
  *exact* column, en-us@150, clean, is the same measure without the service);
* conf: the mean confidence of the best hypothesis;
* turn p50 / p95: the seconds from posting the recording to the reply (recognition, rescoring and
  the agent's turn), the first turn left out; *first* is that first turn, which makes the
  recognizer's files for the workspace's lexicon.

    python benchmarks/bench_web_speech.py --every 6 --offset 3
    python benchmarks/bench_web_speech.py --every 6 --offset 3 --json

Needs espeak-ng (Debian) and the voice extra (pocketsphinx, python-multipart).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_speech import read_rows, request  # noqa: E402

RATES = (16000, 48000)


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--every", type=int, default=1, help="take every Nth command (default: all)")
    p.add_argument("--offset", type=int, default=0, help="start at this command (0-based)")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    return p


def run(every: int, offset: int) -> dict[str, Any]:
    """The measurements, one entry per rate."""
    from fastapi.testclient import TestClient
    from tqdm import tqdm

    import lexicon
    from dialog.speech import Voice, synthesize, wav_bytes
    from dialog.web.app import create_app
    from dialog.web.sessions import Limits

    rows = read_rows()[offset::every]
    voice = Voice("en-us", 150)
    grammar = lexicon.load_default()
    results: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="bench-web-speech-") as tmp:
        app = create_app(Path(tmp) / "w", agent_params={"policy": "report", "learn_words": False},
                         limits=Limits(opens_per_minute=100_000, max_sessions_per_client=100_000, max_sessions=100_000))
        with TestClient(app) as client:
            first: float | None = None
            for rate in RATES:
                right, confidences, seconds = 0, [], []
                for text, expected in tqdm(rows, desc=f"{rate} Hz", file=sys.stderr):
                    wav = wav_bytes(synthesize(text, voice, rate=rate))
                    session = client.post("/api/sessions").json()["session"]
                    start = time.perf_counter()
                    reply = client.post(f"/api/sessions/{session}/turns", files={"audio": ("turn.wav", wav, "audio/wav")})
                    took = time.perf_counter() - start
                    if reply.status_code != 200:
                        raise SystemExit(f"{text!r} at {rate} Hz: {reply.status_code} {reply.text}")
                    heard = reply.json()["heard"]
                    right += request(grammar, heard["text"]) == expected
                    confidences.append(heard["confidence"])
                    if first is None:
                        first = took
                    else:
                        seconds.append(took)
                    client.post(f"/api/sessions/{session}/turns", json={"text": "bye"})
                results[str(rate)] = {
                    "commands": len(rows),
                    "exact": right / len(rows),
                    "conf": float(np.mean(confidences)),
                    "turn_p50": float(np.percentile(seconds, 50)),
                    "turn_p95": float(np.percentile(seconds, 95)),
                }
            results["first_turn_seconds"] = first
    return results


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    if args.every < 1 or args.offset < 0:
        raise SystemExit("--every must be 1 or more and --offset 0 or more")
    results = run(args.every, args.offset)
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print("| rate | commands | exact | conf | turn p50 | turn p95 |")
    print("|---|---:|---:|---:|---:|---:|")
    for rate in RATES:
        r = results[str(rate)]
        print(f"| {rate} Hz | {r['commands']} | {100 * r['exact']:.1f}% | {r['conf']:.2f} | "
              f"{r['turn_p50']:.2f} s | {r['turn_p95']:.2f} s |")
    print(f"first turn (makes the recognizer's files): {results['first_turn_seconds']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
