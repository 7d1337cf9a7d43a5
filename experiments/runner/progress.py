"""The runner's progress bar: simulated seconds, and the runs done of all."""

from __future__ import annotations

import sys

from tqdm import tqdm

from experiments.runner.simulator import Task


class RunBar:
    """One progress bar over one or several ``run`` calls: simulated seconds (of the tasks that keep a core
    busy, the 3D runs, when there are any, else of the others) and, in its description, the runs done of all."""

    def __init__(self, seconds: float, runs: int, counted: str = "3d", show: bool | None = None):
        self.counted = counted
        self.runs, self.done = runs, 0
        self.bar = tqdm(total=seconds, unit="sim s", smoothing=0.05, dynamic_ncols=True,
                        disable=not (sys.stderr.isatty() if show is None else show))
        self.bar.set_description(f"runs 0/{runs}")

    def advance(self, task: Task, seconds: float) -> None:
        if task.simulator.name == self.counted:
            self.bar.update(seconds)

    def run_done(self, task: Task, reported: float) -> None:
        self.done += 1
        self.bar.set_description(f"runs {self.done}/{self.runs}")
        self.advance(task, max(0.0, task.sim_seconds - reported))

    def write(self, message: str) -> None:
        """A line above the bar, on stderr."""
        tqdm.write(message, file=sys.stderr)

    def close(self) -> None:
        self.bar.close()

    @classmethod
    def for_tasks(cls, tasks: list[Task], show: bool | None = None, more_runs: int = 0) -> "RunBar":
        long = [t for t in tasks if t.simulator.per_core] or tasks
        counted = long[0].simulator.name if long else ""
        return cls(sum(t.sim_seconds for t in tasks if t.simulator.name == counted), len(tasks) + more_runs,
                   counted, show)
