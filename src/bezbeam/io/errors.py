"""The one error type of the io layer."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input file: which file, where in it, and what is wrong.

    ``str()`` is ``"FILE: WHERE: WHAT"``; empty parts are left out.

    Parameters
    ----------
    file
        The file as the user named it (empty if there is no file).
    where
        The place in the file, e.g. ``"dofs[3][1]"`` or ``"line 5, column r_x.y"``.
    what
        What is wrong there.
    """

    def __init__(self, file: str, where: str, what: str) -> None:
        self.file = str(file)
        self.where = str(where)
        self.what = str(what)
        super().__init__(self.file, self.where, self.what)

    def __str__(self) -> str:
        return ": ".join(part for part in (self.file, self.where, self.what) if part)
