import sys
from pathlib import Path

import pytest
import torch

# Lets tests import the shared plain reference implementation (tests/reference.py).
sys.path.insert(0, str(Path(__file__).parent))


@pytest.fixture(scope="module")
def one_torch_thread():
    """Small models on a shared 2-core machine: one intra-op thread is several times faster
    than two competing with other processes."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)
