"""The shipped default domain, and the files a workspace keeps of it.

``grammars`` is data: the default domain's lexicon, types, ASP program, dialog
parameters and language templates live in ``grammars/default/`` and are read
through :mod:`importlib.resources`, never relative to the current directory.
``not_names.txt`` lists what people say instead of a name ("yes", "i don't
know", "bye", "to"); the knowledge base refuses those as names
(``kb.is_refused_name``).

A *workspace* is a directory in which one robot keeps what it knows and learns
(its KB, its lexicon, solved policies, transcripts). Every command finds it by
one rule, :func:`resolve_workspace`: the ``--workspace`` option, then the
``CCGDIALOG_WORKSPACE`` environment variable, then the default directory. Every layer writes its
own part of the workspace through :func:`atomic_write` under :func:`file_lock`,
so a crash at any point leaves the old file or the new one, never a broken one
(and no temporary file); a lock file that is a symbolic link is refused
(:class:`FileLockError`), never followed.

Layout of a workspace (each part owned by one package)::

    WORKSPACE/kb/          ASP files            (kb)
    WORKSPACE/lexicon/     lexicon and types    (lexicon)
    WORKSPACE/policies/    solved policy cache  (dialog)
    WORKSPACE/transcripts/ JSON-lines dialogs   (dialog)
    WORKSPACE/pairs/       training pairs       (lexicon learning)
    WORKSPACE/dialog.yaml  parameter overrides  (dialog, optional)
    WORKSPACE/.journal/    pending changes of live dialogs, undone after a crash (grammars)

A dialog records how to undo each name it learns in the workspace's learning journal
(:class:`Journal`) before it writes it; :func:`recover_workspace`, run when a command opens the
workspace, takes back what dialogs that died unconfirmed had written, and finishes what a command
that edits several files as one unit (an entity and its words) had begun (:data:`FINISH`).
"""

from __future__ import annotations

from grammars._files import (
    FileLockError,
    FileLockTimeout,
    ResolvedWorkspace,
    WORKSPACE_ENV,
    atomic_write,
    default_workspace,
    domain_file,
    domain_files,
    file_lock,
    resolve_workspace,
)
from grammars._journal import (FINISH, JOURNAL_DIR, MARK_FILES, Journal, Recovery, Undo, crash_point, held_keys,
                               keep_name, pending_keys, recover_workspace, remove_name, restore_removed, unconfirmed_keys)
from grammars._lazy import lazy_face
from grammars._reading import WorkspaceFileError, link_out_of_workspace, read_workspace_text, refuse_link_out, utf8_error_position

__all__ = [
    "FINISH",
    "FileLockError",
    "FileLockTimeout",
    "JOURNAL_DIR",
    "Journal",
    "MARK_FILES",
    "Recovery",
    "ResolvedWorkspace",
    "Undo",
    "WORKSPACE_ENV",
    "WorkspaceFileError",
    "atomic_write",
    "crash_point",
    "default_workspace",
    "domain_file",
    "domain_files",
    "file_lock",
    "held_keys",
    "keep_name",
    "lazy_face",
    "link_out_of_workspace",
    "pending_keys",
    "read_workspace_text",
    "recover_workspace",
    "refuse_link_out",
    "remove_name",
    "resolve_workspace",
    "restore_removed",
    "unconfirmed_keys",
    "utf8_error_position",
]
