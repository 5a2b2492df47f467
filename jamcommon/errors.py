"""Exceptions the CLI reports as one line (the culprit named) instead of a traceback."""


class UserError(Exception):
    """Bad input the user can fix: a missing folder, an unreadable dump, a bad case key."""
