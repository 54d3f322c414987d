"""The recognizer's grammar, made from the workspace's lexicon: vocabulary, language model, dictionary.

The recognizer only hears words it has a pronunciation and a probability for. :func:`vocabulary`
collects them from a :class:`lexicon.Grammar`: every word an entry covers, the phrases of the items,
people and rooms (the slots of the sentence frames in ``frames.txt``), and the letters a to z for
spelling. :func:`corpus` fills the frames with the lexicon's phrases; :func:`arpa` estimates a
trigram language model from it (Witten-Bell interpolation, written in the ARPA backoff format
pocketsphinx reads); :func:`dictionary` gives every word its pronunciations, from pocketsphinx's
CMU dictionary where it has them, else from espeak-ng's phonemes or the word's letters.

:func:`prepare` writes these files once per lexicon into ``WORKSPACE/speech/<fingerprint>/``, the
fingerprint being a digest of everything they are made from, so a lexicon that grows (a person
learned) gets new files on the next recognition and an unchanged one reuses them.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections import defaultdict
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from grammars import atomic_write
from lexicon import Grammar

from dialog.speech.errors import SpeechError, SpeechToolMissing
from dialog.speech.pronounce import ARPABET, LETTERS, from_ipa, spelled

__all__ = [
    "CLITICS",
    "DETERMINERS",
    "PRONOUNS",
    "ModelFiles",
    "PROMPTS",
    "SLOT_TYPES",
    "Vocabulary",
    "arpa",
    "corpus",
    "dictionary",
    "frames",
    "jsgf",
    "prepare",
    "spelling_corpus",
    "spelling_jsgf",
    "vocabulary",
]

#: Bump when the files' recipe changes, so cached files made the old way are not reused.
RECIPE = "speech-grammar-4"

#: The semantic type whose lexeme phrases fill each slot of a frame.
SLOT_TYPES: Mapping[str, str] = {"item": "it", "person": "pe", "room": "ro"}

#: What ``{det}`` stands for ("" is no determiner).
DETERMINERS: tuple[str, ...] = ("", "a", "an", "the", "some")

#: What ``{pronoun}`` stands for: the object pronouns a request names its recipient with.
PRONOUNS: tuple[str, ...] = ("me", "him", "her", "us", "them")

#: How the pieces of a contraction are said: the tokenizer splits "i'd" into "i d" and "alice's"
#: into "alice s", and the letter's name ("D IY") is not what anyone says there. Also the weak
#: form of "her" ("bring her a coffee" as "bring 'er a coffee"), which the CMU dictionary lacks.
CLITICS: Mapping[str, tuple[tuple[str, ...], ...]] = {
    "d": (("D",),), "ll": (("L",), ("AH", "L")), "m": (("M",),), "re": (("R",), ("ER",)),
    "s": (("Z",), ("S",)), "t": (("T",),), "ve": (("V",), ("AH", "V")), "her": (("ER",),),
}

# How much the lexicon's words and phrases said alone weigh, against 1 for each frame: enough for
# every word to be heard, little enough not to drown the frames' word order.
_ALONE = 0.05


@dataclass(frozen=True, slots=True)
class Vocabulary:
    """What the recognizer can hear, taken from a lexicon.

    Attributes:
        words: every word, sorted (the lexicon's words and the letters a to z).
        slots: for each slot of the frames, its phrases (each a tuple of words), sorted.
        phrases: every multi-word phrase of the lexicon's lexemes, sorted.
    """

    words: tuple[str, ...]
    slots: tuple[tuple[str, tuple[tuple[str, ...], ...]], ...]
    phrases: tuple[tuple[str, ...], ...]

    def slot(self, name: str) -> tuple[tuple[str, ...], ...]:
        """The phrases of slot ``name``."""
        return dict(self.slots)[name]

    def fingerprint(self, frames_text: str) -> str:
        """A digest of this vocabulary, the frames and the recipe: equal inputs, equal files."""
        h = hashlib.sha256(RECIPE.encode())
        for part in (frames_text, "\n".join(self.words), repr(self.slots), repr(self.phrases)):
            h.update(b"\0" + part.encode("utf-8"))
        return h.hexdigest()[:16]


def vocabulary(grammar: Grammar) -> Vocabulary:
    """The words, slot phrases and phrases of ``grammar``, plus the letters a to z."""
    words = set(grammar.words()) | set(LETTERS)
    slots = tuple(
        (slot, tuple(sorted({tuple(lx.words) for lx in grammar.lexemes_of_type(type_)})))
        for slot, type_ in sorted(SLOT_TYPES.items())
    )
    phrases = tuple(sorted({tuple(lx.words) for lx in grammar.lexemes if len(lx.words) > 1}))
    return Vocabulary(tuple(sorted(words)), slots, phrases)


def frames() -> str:
    """The text of the shipped sentence frames (``dialog/speech/frames.txt``)."""
    return resources.files("dialog.speech").joinpath("frames.txt").read_text(encoding="utf-8")


def _frame_lines(text: str) -> list[tuple[int, list[str]]]:
    return [
        (number, line.split())
        for number, line in enumerate(text.splitlines(), start=1)
        if line.strip() and not line.lstrip().startswith("#")
    ]


def corpus(vocab: Vocabulary, frames_text: str | None = None) -> list[tuple[tuple[str, ...], float]]:
    """Weighted sentences to estimate the language model from.

    Each frame's fillings share a weight of 1; each word and phrase of the lexicon alone has a small
    weight; each person's name spelled ("n a t e"), and said then spelled, has weight 1, as do the
    single letters together.

    Raises:
        SpeechError: for a frame with an unknown slot or a word the lexicon does not know, as
            ``frames.txt:LINE: ...``.
    """
    text = frames() if frames_text is None else frames_text
    known = set(vocab.words)
    slots = dict(vocab.slots)
    out: list[tuple[tuple[str, ...], float]] = []
    for number, tokens in _frame_lines(text):
        options: list[list[tuple[str, ...]]] = []
        for token in tokens:
            if token == "{det}":
                options.append([tuple(d.split()) for d in DETERMINERS])
            elif token == "{pronoun}":
                options.append([(p,) for p in PRONOUNS])
            elif token.startswith("{") and token.endswith("}"):
                if token[1:-1] not in slots:
                    raise SpeechError(f"frames.txt:{number}: unknown slot {token}, expected {{det}}, {{pronoun}} or one of {sorted(slots)}")
                options.append(list(slots[token[1:-1]]) or [()])
            elif token not in known:
                raise SpeechError(f"frames.txt:{number}: the lexicon does not know the word {token!r}")
            else:
                options.append([(token,)])
        fillings: list[tuple[str, ...]] = [()]
        for choice in options:
            fillings = [f + c for f in fillings for c in choice]
        fillings = [f for f in fillings if f]
        out.extend((f, 1.0 / len(fillings)) for f in fillings)
    out.extend(((w,), _ALONE) for w in vocab.words)
    out.extend((p, _ALONE) for p in vocab.phrases)
    for name in vocab.slot("person"):
        letters = tuple(c for c in "".join(name) if c in LETTERS)
        out.append((letters, 0.5))
        out.append((name + letters, 0.5))
    out.append((tuple(sorted(LETTERS)), 1.0))
    return out


def arpa(sentences: Iterable[tuple[Sequence[str], float]], order: int = 3) -> str:
    """A language model of ``order`` estimated from weighted ``sentences``, in ARPA format.

    Witten-Bell interpolation: ``p(w|h) = (c(hw) + T(h) p(w|h')) / (c(h) + T(h))`` with ``T(h)`` the
    number of distinct words after ``h`` and ``h'`` the history without its first word; the unigram
    level interpolates with the uniform distribution. In the backoff format this is exactly the
    listed probabilities with backoff weight ``T(h) / (c(h) + T(h))``.

    Raises:
        ValueError: for an order below 1 or no sentence.
    """
    if order < 1:
        raise ValueError(f"order: expected 1 or more, found {order}")
    counts: list[dict[tuple[str, ...], float]] = [defaultdict(float) for _ in range(order + 1)]
    for words, weight in sentences:
        s = ("<s>", *words, "</s>")
        for n in range(1, order + 1):
            for i in range(len(s) - n + 1):
                gram = s[i : i + n]
                if gram == ("<s>",):
                    continue
                counts[n][gram] += weight
    if not counts[1]:
        raise ValueError("no sentence to estimate a language model from")
    # histories: total count and number of distinct followers
    total: list[dict[tuple[str, ...], float]] = [defaultdict(float) for _ in range(order + 1)]
    types: list[dict[tuple[str, ...], int]] = [defaultdict(int) for _ in range(order + 1)]
    for n in range(1, order + 1):
        for gram, c in counts[n].items():
            total[n][gram[:-1]] += c
            types[n][gram[:-1]] += 1
    vocab = sorted(w for (w,) in counts[1])
    size = len(vocab)
    memo: dict[tuple[str, ...], float] = {}

    def prob(gram: tuple[str, ...]) -> float:
        hit = memo.get(gram)
        if hit is not None:
            return hit
        n, history = len(gram), gram[:-1]
        lower = 1.0 / size if n == 1 else prob(gram[1:])
        c, t = total[n].get(history, 0.0), types[n].get(history, 0)
        p = lower if c == 0 else (counts[n].get(gram, 0.0) + t * lower) / (c + t)
        memo[gram] = p
        return p

    def backoff(history: tuple[str, ...]) -> float | None:
        n = len(history) + 1
        if n > order or history not in total[n]:
            return None
        return types[n][history] / (total[n][history] + types[n][history])

    lines = ["\\data\\"]
    listed: list[list[tuple[str, ...]]] = [[]]
    for n in range(1, order + 1):
        grams: list[tuple[str, ...]] = sorted(counts[n]) if n > 1 else [("<s>",), *((w,) for w in vocab)]
        listed.append(grams)
        lines.append(f"ngram {n}={len(grams)}")
    lines.append("")
    for n in range(1, order + 1):
        lines.append(f"\\{n}-grams:")
        for gram in listed[n]:
            p = -99.0 if gram == ("<s>",) else math.log10(prob(gram))
            bow = backoff(gram)
            text = f"{p:.6f}\t{' '.join(gram)}"
            lines.append(text if bow is None else f"{text}\t{math.log10(bow):.6f}")
        lines.append("")
    lines.append("\\end\\")
    return "\n".join(lines) + "\n"


def _cmudict(path: Path) -> dict[str, list[tuple[str, ...]]]:
    entries: dict[str, list[tuple[str, ...]]] = defaultdict(list)
    with path.open(encoding="utf-8") as f:
        for line in f:
            parts = line.split()
            if len(parts) >= 2:
                word = parts[0].split("(")[0]
                entries[word].append(tuple(p for p in parts[1:] if not p.startswith("#")))
    return entries


def dictionary(words: Iterable[str], base: Path, *, use_espeak: bool = True) -> dict[str, tuple[tuple[str, ...], ...]]:
    """Pronunciations of ``words``: the CMU dictionary at ``base`` where it has the word, else espeak-ng's
    phonemes mapped to ARPAbet (``use_espeak``), else the word said letter by letter. A single
    letter is also said as its name, and the pieces of contractions (:data:`CLITICS`: "ellen's"
    read as "ellen s", the ``s`` as /z/ and /s/) as they sound.
    """
    from dialog.speech.synth import espeak_available, ipa

    cmu = _cmudict(base)
    espeak = use_espeak and espeak_available()
    out: dict[str, tuple[tuple[str, ...], ...]] = {}
    for word in sorted(set(words)):
        options = list(cmu.get(word, ()))
        if word in LETTERS and LETTERS[word] not in options:
            options.append(LETTERS[word])
        options.extend(o for o in CLITICS.get(word, ()) if o not in options)
        if not options:
            made: tuple[str, ...] = ()
            if espeak:
                try:
                    made = from_ipa(ipa(word))
                except (ValueError, SpeechToolMissing):
                    made = ()
            if not made:
                try:
                    made = spelled(word)
                except ValueError:
                    continue  # nothing to say: a word of punctuation only
            options.append(made)
        out[word] = tuple(dict.fromkeys(o for o in options if o and set(o) <= ARPABET))
    return {w: o for w, o in out.items() if o}


def _jsgf_safe(word: str) -> bool:
    # a JSGF token may not hold these; a word that does is left out of the grammar (not of the model)
    return bool(word) and not any(c in word for c in ';=|*+<>()[]{}"/\\') and not word.isspace()


def jsgf(vocab: Vocabulary, frames_text: str | None = None, heard: Iterable[str] | None = None) -> str:
    """The frames as a finite-state grammar (JSGF): each frame one alternative, each slot a rule whose
    phrases are equally likely, so "bring coffee to alice" and "bring burger to dave" are as likely
    as each other, whatever the number of items and people.

    ``heard``: the words with a pronunciation; a frame or phrase with another word is left out (the
    decoder cannot say it). Frames are checked as :func:`corpus` checks them.

    >>> import lexicon
    >>> text = jsgf(vocabulary(lexicon.load_default()), "bring {det} {item} to {person}\\nyes\\n")
    >>> text.splitlines()[2]
    'public <utterance> = ( bring [<det>] <item> to <person> ) | ( yes );'

    Raises:
        SpeechError: for a frame with an unknown slot or a word the lexicon does not know.
    """
    text = frames() if frames_text is None else frames_text
    corpus(vocab, text)  # the same checks, with the same messages
    sayable = set(vocab.words) if heard is None else set(heard)
    slots = {
        name: [p for p in phrases if p and all(w in sayable and _jsgf_safe(w) for w in p)]
        for name, phrases in vocab.slots
    }
    rules: dict[str, list[str]] = {
        "det": [d for d in DETERMINERS if d and d in sayable],
        "pronoun": [p for p in PRONOUNS if p in sayable],
        **{name: sorted(" ".join(p) for p in phrases) for name, phrases in slots.items()},
    }
    alternatives: list[str] = []
    for _, tokens in _frame_lines(text):
        parts: list[str] = []
        for token in tokens:
            if token.startswith("{") and token.endswith("}"):
                name = token[1:-1]
                if not rules[name]:
                    break  # an empty slot (no room in this lexicon): the frame cannot be said
                parts.append("[<det>]" if name == "det" else f"<{name}>")
            elif token in sayable and _jsgf_safe(token):
                parts.append(token)
            else:
                break
        else:
            alternatives.append(f"( {' '.join(parts)} )")
    if not alternatives:
        raise SpeechError("frames.txt: no frame can be said with the lexicon's words")
    lines = ["#JSGF V1.0;", "grammar utterances;", f"public <utterance> = {' | '.join(alternatives)};"]
    lines.extend(f"<{name}> = {' | '.join(options)};" for name, options in sorted(rules.items()) if options)
    return "\n".join(lines) + "\n"


def spelling_jsgf(vocab: Vocabulary, heard: Iterable[str] | None = None) -> str:
    """The grammar of one spelled letter, for the name prompt: a spelling is heard letter by letter,
    each stretch of speech between pauses decoded alone (:mod:`dialog.speech.spelling`), so a
    letter cannot run into the next or be heard twice.

    >>> import lexicon
    >>> spelling_jsgf(vocabulary(lexicon.load_default())).splitlines()[2][:40]
    'public <letter> = a | b | c | d | e | f '
    """
    sayable = set(vocab.words) if heard is None else set(heard)
    letters = sorted(w for w in LETTERS if w in sayable)
    if not letters:
        raise SpeechError("no letter a to z has a pronunciation: nothing to spell with")
    return "\n".join(["#JSGF V1.0;", "grammar spellings;", f"public <letter> = {' | '.join(letters)};"]) + "\n"


@dataclass(frozen=True, slots=True)
class ModelFiles:
    """The recognizer's files for one lexicon.

    Attributes:
        directory: where they are (``WORKSPACE/speech/<fingerprint>``).
        fingerprint: the digest of what they were made from.
        language_model: the ARPA trigram model.
        dictionary: the pronunciation dictionary (CMU format).
        words: the words of the dictionary, sorted.
        grammar: the finite-state grammar (JSGF) of the same prompt: the frames' sentences and
            nothing else (:func:`jsgf`), or the letters of a spelling (:func:`spelling_jsgf`).
    """

    directory: Path
    fingerprint: str
    language_model: Path
    dictionary: Path
    words: tuple[str, ...]
    grammar: Path | None = None


def _base_dictionary() -> Path:
    try:
        from pocketsphinx import get_model_path
    except ImportError:
        raise SpeechToolMissing("pocketsphinx is not installed (pip install 'ccgdialog[voice]')") from None
    return Path(get_model_path("en-us")) / "cmudict-en-us.dict"


def spelling_corpus(vocab: Vocabulary) -> list[tuple[tuple[str, ...], float]]:
    """Weighted sentences for the name prompt, where a name the robot does not know is spelled.

    Every pair of letters (so any letter may follow any other, and the model is a loop over
    letters), the answer frames of ``frames.txt`` that give a name ("her name is {person}") with
    the lexicon's people, each person's name alone, spelled, and said then spelled.
    """
    letters = sorted(LETTERS)
    out: list[tuple[tuple[str, ...], float]] = [((a, b), 4.0 / len(letters) ** 2) for a in letters for b in letters]
    out.extend(((a,), 1.0 / len(letters)) for a in letters)
    known = set(vocab.words)
    for name in vocab.slot("person"):
        spelled_letters = tuple(c for c in "".join(name) if c in LETTERS)
        out.extend([(name, 0.5), (spelled_letters, 0.5), (name + spelled_letters, 0.5)])
        out.extend((tuple(f.replace("{person}", " ".join(name)).split()), 0.25) for f in _NAME_FRAMES if set(f.split()) - {"{person}"} <= known)
    return out


# How people give a name at the name prompt ("her name is nate"): the frames' words must be the lexicon's.
_NAME_FRAMES = ("his name is {person}", "her name is {person}", "the name is {person}", "it is {person}")

#: The prompts :func:`prepare` makes a model for: the request and the answers to questions, and
#: the name prompt (:func:`spelling_corpus`).
PROMPTS = ("request", "name")


def prepare(grammar: Grammar, workspace: str | os.PathLike[str], *, frames_text: str | None = None, prompt: str = "request") -> ModelFiles:
    """The recognizer's files for ``grammar``, made in ``WORKSPACE/speech/<fingerprint>/`` unless there.

    ``prompt``: ``"request"`` for the model of requests and answers (:func:`corpus`, and the
    frames' grammar :func:`jsgf`), ``"name"`` for the name prompt's (:func:`spelling_corpus`, and
    the grammar of spellings :func:`spelling_jsgf`); both share the dictionary.

    Raises:
        SpeechToolMissing: when pocketsphinx (whose dictionary is the base) is not installed.
        SpeechError: for a bad frame.
    """
    text = frames() if frames_text is None else frames_text
    vocab = vocabulary(grammar)
    if prompt not in PROMPTS:
        raise ValueError(f"prompt: expected one of {', '.join(PROMPTS)}, found {prompt!r}")
    fingerprint = vocab.fingerprint(text if prompt == "request" else f"{prompt}\0{text}")
    directory = Path(workspace) / "speech" / fingerprint
    lm, dic, listing = directory / "domain.lm", directory / "domain.dict", directory / "words.txt"
    gram = directory / "domain.gram"
    if not (lm.is_file() and dic.is_file() and gram.is_file() and listing.is_file()):
        sentences = corpus(vocab, text) if prompt == "request" else spelling_corpus(vocab)
        pronunciations = dictionary(vocab.words, _base_dictionary())
        heard = set(pronunciations)
        # a sentence with a word that has no pronunciation cannot be heard: leave it out
        model = arpa([(s, w) for s, w in sentences if set(s) <= heard])
        directory.mkdir(parents=True, exist_ok=True)
        atomic_write(dic, "".join(
            f"{w}{'' if i == 0 else f'({i + 1})'} {' '.join(p)}\n"
            for w, options in sorted(pronunciations.items())
            for i, p in enumerate(options)
        ))
        atomic_write(lm, model)
        atomic_write(gram, jsgf(vocab, text, heard) if prompt == "request" else spelling_jsgf(vocab, heard))
        atomic_write(listing, "\n".join(sorted(pronunciations)) + "\n")  # last: marks a complete set
    words = tuple(listing.read_text(encoding="utf-8").split())
    return ModelFiles(directory, fingerprint, lm, dic, words, gram)
