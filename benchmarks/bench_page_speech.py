"""Spoken turns through the page: the Speak button in headless Chromium against the same WAV posted directly.

For each chosen command of ``tests/data/commands.tsv``, espeak-ng (en-us at 150 words a minute)
speaks it into a WAV file; Chromium is started with that file as its fake microphone
(``--use-file-for-fake-audio-capture``), the page's Speak button records it (MediaRecorder, Opus in
WebM), the page decodes it, resamples it to 16 kHz and posts it; the same file is also posted
directly to a fresh session of the same server. The table prints, for both ways, the share whose
heard best hypothesis parses to the request written beside the command (as
``benchmarks/bench_speech.py`` compares it) and the mean confidence: what the browser's
compression and resampling cost.

    python benchmarks/bench_page_speech.py --every 12 --offset 3

Needs Debian's chromium and espeak-ng, playwright and the voice extra.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from collections.abc import Sequence
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_speech import read_rows, request  # noqa: E402

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run", "--use-fake-ui-for-media-stream", "--use-fake-device-for-media-stream"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _post_audio(url: str, wav: bytes) -> dict[str, Any]:
    boundary = "benchboundary"
    body = (f"--{boundary}\r\nContent-Disposition: form-data; name=\"audio\"; filename=\"turn.wav\"\r\n"
            f"Content-Type: audio/wav\r\n\r\n").encode() + wav + f"\r\n--{boundary}--\r\n".encode()
    req = urllib.request.Request(url, data=body, headers={"Content-Type": f"multipart/form-data; boundary={boundary}"})
    with urllib.request.urlopen(req, timeout=120) as response:
        return dict(json.loads(response.read()))


def _json(url: str, body: Any = None) -> dict[str, Any]:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(url, data=data, headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as response:
        return dict(json.loads(response.read()))


def run(every: int, offset: int) -> dict[str, Any]:
    from playwright.sync_api import sync_playwright
    from tqdm import tqdm

    import lexicon
    from dialog.speech import RATE, Audio, Voice, synthesize, wav_bytes, write_wav

    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("Debian's chromium is not installed (apt-get install chromium)")
    rows = read_rows()[offset::every]
    grammar = lexicon.load_default()
    voice = Voice("en-us", 150)
    counts = {"page": [0, 0.0], "direct": [0, 0.0]}
    with tempfile.TemporaryDirectory(prefix="bench-page-speech-") as tmp:
        port = _free_port()
        url = f"http://127.0.0.1:{port}"
        log = open(Path(tmp) / "serve.log", "w")
        server = subprocess.Popen([sys.executable, "-m", "dialog.cli", "serve", "--workspace", str(Path(tmp) / "w"),
                                   "--port", str(port), "--opens-per-minute", "1000", "--max-sessions-per-client", "1000"], stdout=log, stderr=subprocess.STDOUT,
                                  env=dict(os.environ, CCGDIALOG_PROGRESS="none"))
        try:
            for _ in range(300):
                try:
                    _json(url + "/api/health")
                    break
                except OSError:
                    time.sleep(0.2)
            with sync_playwright() as p:
                for i, (text, expected) in enumerate(tqdm(rows, file=sys.stderr)):
                    words = synthesize(text, voice)
                    audio = Audio(RATE, bytes(RATE) + words.pcm + bytes(RATE))
                    path = write_wav(audio, Path(tmp) / f"{i:03d}.wav")
                    session = _json(url + "/api/sessions", {})["session"]
                    direct = _post_audio(f"{url}/api/sessions/{session}/turns", wav_bytes(audio))["heard"]
                    _json(f"{url}/api/sessions/{session}/turns", {"text": "bye"})
                    browser = p.chromium.launch(executable_path=chromium,
                                                args=[*CHROMIUM_ARGS, f"--use-file-for-fake-audio-capture={path}%noloop"])
                    try:
                        page = browser.new_context(permissions=["microphone"]).new_page()
                        page.set_default_timeout(120_000)
                        page.goto(url + "/")
                        page.wait_for_function("() => document.querySelectorAll('#transcript li.robot').length > 0")
                        page.click("#speak")
                        page.wait_for_function("() => document.querySelectorAll('#transcript li.robot').length > 1")
                        shown = page.locator("#transcript li.robot").last.locator(".heard").text_content() or ""
                    finally:
                        browser.close()
                    heard = shown.removeprefix("heard: ").rsplit(" (confidence ", 1)
                    for way, (said, confidence) in (("page", (heard[0], float(heard[1].rstrip(")")) if len(heard) > 1 else 0.0)),
                                                    ("direct", (direct["text"], direct["confidence"]))):
                        counts[way][0] += request(grammar, said) == expected
                        counts[way][1] += confidence
        finally:
            server.terminate()
            server.wait(timeout=30)
            log.close()
    return {way: {"commands": len(rows), "exact": right / len(rows), "conf": total / len(rows)}
            for way, (right, total) in counts.items()}


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--every", type=int, default=12, help="take every Nth command (default 12)")
    p.add_argument("--offset", type=int, default=3, help="start at this command (0-based; default 3)")
    p.add_argument("--json", action="store_true", help="print the table as JSON")
    args = p.parse_args(argv)
    results = run(args.every, args.offset)
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print("| way | commands | exact | conf |")
    print("|---|---:|---:|---:|")
    for way in ("direct", "page"):
        r = results[way]
        print(f"| {way} | {r['commands']} | {100 * r['exact']:.1f}% | {r['conf']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
