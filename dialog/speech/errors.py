"""The errors of speech input and output.

Every error derives from :class:`SpeechError` (a :class:`dialog.DialogError`) and from the builtin
that fits it. Each renders as one line saying where and why: ``FILE: expected ..., found ...`` for
audio that cannot be used, the missing tool and how to install it for a tool that is not there, the
missing library or device for a microphone that cannot be opened.
"""

from __future__ import annotations

from dialog.errors import DialogError

__all__ = ["AudioFormatError", "NoAudioDevice", "SpeechError", "SpeechToolMissing"]


class SpeechError(DialogError):
    """Base of every error of :mod:`dialog.speech`."""


class AudioFormatError(SpeechError, ValueError):
    """Audio that cannot be used: not a WAV file, or not 16-bit mono at the rate the recognizer needs."""


class SpeechToolMissing(SpeechError, RuntimeError):
    """A tool speech needs is not installed: Debian's ``espeak-ng`` or the ``pocketsphinx`` package."""


class NoAudioDevice(SpeechError, OSError):
    """No microphone (or speaker) can be opened: sounddevice or its PortAudio library is missing, or
    the machine has no such device; the message says which."""
