"""Errors a user can cause: each carries one sentence, and the command exits non-zero with it."""


class UserError(Exception):
    """Something the user asked for that cannot be done; its message is one sentence. Exit status 2."""


class RunsFailed(UserError):
    """Some runs failed while the others went on; what finished is stored. Exit status 1."""
