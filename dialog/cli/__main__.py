"""``python -m dialog.cli``: the ``ccgdialog`` command."""

from dialog.cli.app import main

__all__: list[str] = []

if __name__ == "__main__":
    raise SystemExit(main())
