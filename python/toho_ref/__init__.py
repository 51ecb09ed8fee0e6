"""PyTorch reference of the TOHO networks and the toho-weights file format (docs/WEIGHTS.md).

Submodules: manifest (pure Python), safetensors_io (numpy), modules and training (torch)."""
from .manifest import (Manifest, derived_sizes, expected_tensors, preset, validate_manifest,  # noqa: F401
                       validate_tensors)

__all__ = ["read_safetensors", "write_safetensors", "Manifest", "derived_sizes", "expected_tensors",
           "preset", "validate_manifest", "validate_tensors"]


def __getattr__(name):  # numpy is imported only when the file functions are used
    if name in ("read_safetensors", "write_safetensors"):
        from . import safetensors_io
        return getattr(safetensors_io, name)
    raise AttributeError(f"module 'toho_ref' has no attribute {name!r}")
