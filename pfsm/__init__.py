"""The paper's macroscopic model of the clustering experiment: a probabilistic finite state machine (PFSM).

Plain numpy, and numba for the simulation's inner loop; it imports nothing of MuJoCo, ``mjsim`` or
``controllers``: the sizes and tables it needs come in as parameters.
"""

from pfsm.calibration import Calibration, calibrate
from pfsm.geometry import Geometry
from pfsm.interference import Interference
from pfsm.model import PFSM, RECORDED, Records, iteration_path, record_times
from pfsm.tables import PAPER_CONSTRUCTION, PAPER_DESTRUCTION, InverseLinear, Table, paper_tables

__all__ = ["Calibration", "Geometry", "Interference", "InverseLinear", "PAPER_CONSTRUCTION", "PAPER_DESTRUCTION", "PFSM",
           "RECORDED", "Records", "Table", "calibrate", "iteration_path", "paper_tables", "record_times"]
