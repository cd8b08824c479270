from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1] / ".." / "shared"
DATA = SHARED / "data"


@pytest.fixture(scope="session")
def data_dir() -> Path:
    if not DATA.is_dir():
        pytest.skip("../shared/data is not next to the repository")
    return DATA


def at(folder: Path, message: str) -> str:
    """``"f.yaml:12: text"`` -> the message as users see it for a file in ``folder``."""
    name, rest = message.split(":", 1)
    return f"{folder / name}:{rest}"
