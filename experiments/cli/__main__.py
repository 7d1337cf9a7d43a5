"""``python -m experiments.cli``: the ``khepera`` command."""

from experiments.cli import console

console()
