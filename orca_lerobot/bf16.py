"""Whether bf16 autocast pays on a device, so that a config's "bf16 on" never makes training slower.

On a CPU, PyTorch runs bf16 matmuls natively only with AMX or AVX512-BF16; elsewhere it emulates
them. Measured on an AVX2-only AMD EPYC (one thread, a 256-512-512-17 MLP's forward and backward,
batch 1,536): bf16 autocast 40.5-42.0 s against fp32 5.2-5.6 s for 20 steps, about 8x slower; a PPO
iteration of the teacher there ran 206-232 env steps/s against 856-934 in fp32.
"""

from __future__ import annotations

import torch


def native_bf16(device: str | torch.device) -> bool:
    """True where bf16 math runs in hardware: a CUDA device that supports it, a CPU with AMX or
    AVX512-BF16; other backends keep their own autocast rules."""
    kind = torch.device(device).type
    if kind == "cuda":
        return torch.cuda.is_available() and torch.cuda.is_bf16_supported()
    if kind == "cpu":
        probes = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")
        return any(getattr(torch.cpu, name, lambda: False)() for name in probes)
    return True


def use_bf16(requested: bool, device: str | torch.device, what: str) -> bool:
    """``requested``, unless the device lacks native bf16: then fp32, said in one line."""
    if requested and not native_bf16(device):
        print(
            f"{what}: bf16 autocast off, fp32 instead: this {torch.device(device).type} has no native bf16 "
            "(AMX or AVX512-BF16), where bf16 runs about 8x slower (orca_lerobot/bf16.py)",
            flush=True,
        )
        return False
    return requested
