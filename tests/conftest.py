import sys
from pathlib import Path

# Lets tests import the shared plain reference implementation (tests/reference.py).
sys.path.insert(0, str(Path(__file__).parent))
