"""The shipped default domain, and the files a workspace keeps of it.

``grammars`` is data: the default domain's lexicon, types, ASP program, dialog
parameters and language templates live in ``grammars/default/`` and are read
through :mod:`importlib.resources`, never relative to the current directory.

A *workspace* is a directory in which one robot keeps what it knows and learns
(its KB, its lexicon, solved policies, transcripts). Every layer writes its
own part of the workspace through :func:`atomic_write` under :func:`file_lock`,
so a crash at any point leaves the old file or the new one, never a broken one.

Layout of a workspace (each part owned by one package)::

    WORKSPACE/kb/          ASP files            (kb)
    WORKSPACE/lexicon/     lexicon and types    (lexicon)
    WORKSPACE/policies/    solved policy cache  (dialog)
    WORKSPACE/transcripts/ JSON-lines dialogs   (dialog)
    WORKSPACE/pairs/       training pairs       (lexicon learning)
    WORKSPACE/dialog.yaml  parameter overrides  (dialog, optional)
"""

from __future__ import annotations

from grammars._files import (
    FileLockError,
    FileLockTimeout,
    atomic_write,
    default_workspace,
    domain_file,
    domain_files,
    file_lock,
)

__all__ = [
    "FileLockError",
    "FileLockTimeout",
    "atomic_write",
    "default_workspace",
    "domain_file",
    "domain_files",
    "file_lock",
]
