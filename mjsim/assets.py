"""Where the MJCF models and the measured data live."""

from pathlib import Path

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"
ROBOT_XML = MODELS_DIR / "khepera.xml"
SEED_XML = MODELS_DIR / "seed.xml"
WALL_RESPONSE_CSV = Path(__file__).resolve().parent / "data" / "khepera_wall_response.csv"
