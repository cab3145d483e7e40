"""One intra-op thread for the small tensors of these tests: on a shared 2-core machine,
OpenMP spin-waiting with 2 threads makes them up to 20x slower."""

import pytest
import torch


@pytest.fixture(autouse=True)
def _one_torch_thread():
    previous = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(previous)
