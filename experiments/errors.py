"""Errors a user can cause: each carries one sentence, and the command exits non-zero with it."""


class UserError(Exception):
    """Something the user asked for that cannot be done; its message is one sentence."""
