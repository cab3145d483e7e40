"""train.device resolution (the CPU path is what the tests run; this torch build has no CUDA)."""

import pytest
import torch

from crossmodal_ros.training.loop import resolve_device


def test_auto_is_the_cpu_without_cuda():
    assert torch.cuda.is_available() or resolve_device("auto") == torch.device("cpu")


def test_cpu_is_always_the_cpu():
    assert resolve_device("cpu") == torch.device("cpu")


@pytest.mark.skipif(torch.cuda.is_available(), reason="a CUDA device exists")
def test_cuda_without_a_gpu_is_a_clear_error():
    with pytest.raises(ValueError, match="no CUDA device"):
        resolve_device("cuda")


def test_unknown_device_names_the_choices():
    with pytest.raises(ValueError, match="auto, cpu or cuda"):
        resolve_device("gpu")
