"""Where the MJCF models and the measured data live: in an installed package, the data folder
``mjsim/models`` (the checkout's top-level ``models/``, which the wheel carries there); in a checkout,
``models/`` itself."""

from pathlib import Path

_HERE = Path(__file__).resolve().parent
MODELS_DIR = _HERE / "models" if (_HERE / "models" / "khepera.xml").is_file() else _HERE.parent / "models"
ROBOT_XML = MODELS_DIR / "khepera.xml"
SEED_XML = MODELS_DIR / "seed.xml"
WALL_RESPONSE_CSV = _HERE / "data" / "khepera_wall_response.csv"


def model_version() -> str:
    """The robot model's version, as ``khepera.xml`` states it (``<custom><text name="model_version">``)."""
    import xml.etree.ElementTree as ElementTree

    text = ElementTree.parse(ROBOT_XML).getroot().find("custom/text[@name='model_version']")
    return text.get("data") if text is not None else "unknown"
