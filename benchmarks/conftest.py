import os
from pathlib import Path

import pytest

SHARED = Path(os.environ.get("UAVFIRE_SHARED", Path(__file__).resolve().parents[2] / "shared"))
MOVINGAI = SHARED / "data" / "movingai"


@pytest.fixture(scope="session")
def movingai_dir() -> Path:
    if not (MOVINGAI / "Simple.3dmap").is_file():
        pytest.fail(f"MovingAI benchmark files not found in {MOVINGAI}; set UAVFIRE_SHARED")
    return MOVINGAI
