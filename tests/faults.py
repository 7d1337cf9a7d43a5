"""Run the ``khepera`` command and kill it (SIGKILL, as ``kill -9`` does) at a chosen stage of its work:

    python tests/faults.py STAGE N ARGS...

kills the process at the N-th time (from 1) it reaches STAGE (``STAGES``), then runs ``khepera ARGS``. Used
by ``test_faults.py``; the runs must be in one process (``--jobs 1``) for the stage to be seen.
"""

import os
import signal
import sys

STAGES = {
    "stored": "after a task's results and its marker are stored",
    "marker": "after a replication's files are written, before its marker",
    "table": "after one of the folder's tables is put together",
    "figure": "while a figure is saved",
    "picture": "after one of the pictures is saved",
    "finished": "before run.json says finished",
    "half-written": "half way through writing a table (its temporary file left behind)",
    "report": "before the reproduction's report is written",
}


def install(stage: str, n: int) -> None:
    from experiments import plotting, records
    from experiments.reproduction import report
    from experiments.runner import three_d
    from mjsim import render

    count = [0]

    def reached():
        count[0] += 1
        if count[0] == n:
            os.kill(os.getpid(), signal.SIGKILL)

    def after(function):
        def wrapped(*args, **kwargs):
            result = function(*args, **kwargs)
            reached()
            return result
        return wrapped

    def before(function, when=lambda *args, **kwargs: True):
        def wrapped(*args, **kwargs):
            if when(*args, **kwargs):
                reached()
            return function(*args, **kwargs)
        return wrapped

    if stage == "stored":
        three_d.ThreeD.store = after(three_d.ThreeD.store)
        from experiments.runner import macro
        macro.PFSMRun.store = after(macro.PFSMRun.store)
    elif stage == "marker":
        three_d.write_json = before(three_d.write_json, lambda path, content: path.name == "replication.json")
    elif stage == "table":
        three_d.join_tables = after(three_d.join_tables)
    elif stage == "figure":
        plotting.save = before(plotting.save)
    elif stage == "picture":
        render.save_png = after(render.save_png)
    elif stage == "finished":
        from experiments.runner import scheduler
        scheduler.write_json = before(scheduler.write_json, lambda path, content: content.get("status") == "finished")
    elif stage == "half-written":
        real = three_d.join_tables

        def half(parts, out):
            if parts:
                text = parts[0].read_text()
                records.partial_name(out).write_text(text[:len(text) // 2])
                reached()
            return real(parts, out)
        three_d.join_tables = half
    elif stage == "report":
        report.write = before(report.write)
    else:
        raise SystemExit(f"unknown stage {stage!r}; one of {', '.join(STAGES)}")


if __name__ == "__main__":
    install(sys.argv[1], int(sys.argv[2]))
    from experiments.cli import main

    main(sys.argv[3:])
