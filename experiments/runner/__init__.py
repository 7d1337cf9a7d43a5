"""The runner: configurations of either simulator become tasks, run on local processes or on Ray, and their
run folders made whole (``experiments.runner.scheduler``).

- ``simulator``: what the runner asks of a simulator (``Simulator``) and the ``Task`` a backend runs;
- ``three_d`` and ``replication``: the 3D simulation, one task per replication; ``macro``: the PFSM;
- ``scheduler``: ``run``, over the backends of ``backends``; ``progress``: its progress bar.
"""

from experiments.runner.macro import PFSMRun
from experiments.runner.progress import RunBar
from experiments.runner.scheduler import Configuration, Outcome, pending_tasks, run
from experiments.runner.simulator import Simulator, Task, execute

__all__ = ["Configuration", "Outcome", "PFSMRun", "RunBar", "Simulator", "Task", "ThreeD", "execute",
           "pending_tasks", "run"]


def __getattr__(name: str):
    """``ThreeD`` is loaded when first used: with it come MuJoCo and the 3D model, which a PFSM run does not
    need (PEP 562)."""
    if name != "ThreeD":
        raise AttributeError(f"module 'experiments.runner' has no attribute {name!r}")
    from experiments.runner.three_d import ThreeD

    globals()["ThreeD"] = ThreeD
    return ThreeD
