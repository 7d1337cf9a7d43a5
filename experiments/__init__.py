"""Everything that runs the two simulators (3D and PFSM) and reads their records.

For scripts and notebooks: ``Experiment`` (what to run), ``run_3d`` and ``run_pfsm`` (run it into a folder,
as ``khepera run`` and ``khepera pfsm`` do), ``RunFolder`` and ``timeseries_arrays`` (read what a run left).
They are loaded when first used, so that ``import experiments.<module>`` stays light.
"""

import importlib

_EXPORTS = {"Experiment": "experiments.experiment", "ExperimentError": "experiments.experiment",
            "RunFolder": "experiments.records", "timeseries_arrays": "experiments.records",
            "Run": "experiments.runs", "run_3d": "experiments.runs", "run_pfsm": "experiments.runs"}
__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'experiments' has no attribute {name!r}")
