"""Where the raw AI2-THOR recordings live beside the checkout (CI copies ``shared/`` there)."""

from pathlib import Path

import pytest

RAW = Path(__file__).resolve().parents[2] / "shared" / "data" / "ai2thor-kitchens"
#: Skip a test (with the reason) when the raw recordings are not beside the checkout.
needs_raw = pytest.mark.skipif(not RAW.is_dir(), reason=f"raw recordings not at {RAW}")
