"""torch, loaded with the OpenMP setting every vision module wants.

OpenMP threads that spin while waiting collapse when the cores are shared (measured on a
busy 2-core machine: 3.1 images/s spinning, 11.6 passive). The setting must be made
before torch loads; an explicit setting in the environment wins.
"""

import os
from typing import Any

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch  # noqa: E402

__all__ = ["PackedRows", "products", "torch"]


def _onednn_linear() -> tuple[Any, Any] | None:
    """oneDNN's prepacked inner product (torch's own CPU compiler uses it), or None."""
    ops = getattr(torch.ops, "mkldnn", None)
    try:
        reorder, linear = ops._reorder_linear_weight, ops._linear_pointwise
    except (AttributeError, RuntimeError):
        return None
    return (reorder, linear) if torch.backends.mkldnn.is_available() else None


_ONEDNN = _onednn_linear()


def products(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B.T`` for float32 NumPy arrays, through oneDNN's inner product, as NumPy.

    Used for the large products of the visual memory (a chunk's or an object's views
    against every node). Measured on this 2-core machine, medians of interleaved runs:
    oneDNN 8.0 ms against 12.2 ms for torch.mm (MKL) on 256 x 2300 x 1280, 1.43 against
    2.29 ms on 30 x 2100 x 1280; torch.mm in turn ran 1.5-2x faster than NumPy's
    OpenBLAS. torch.mm where oneDNN is missing.
    """
    A = A if A.flags.writeable and A.flags.c_contiguous else np.array(A, order="C")
    B = B if B.flags.writeable and B.flags.c_contiguous else np.array(B, order="C")
    a, b = torch.from_numpy(A), torch.from_numpy(B)
    if _ONEDNN is not None:
        try:
            with torch.inference_mode():
                return _ONEDNN[1](a, b, None, "none", [], "").numpy()
        except RuntimeError:
            pass
    return torch.mm(a, b.t()).numpy()


class PackedRows:
    """A fixed float32 matrix ``B`` (rows x d) packed once for repeated ``A @ B.T``.

    oneDNN's inner product on weights reordered for it: a 30 x 2100 x 1280 product took
    1.09 ms against 1.22 ms unpacked and 1.81 ms for torch.mm (medians, interleaved,
    this 2-core machine; float32 throughout, the same values to rounding). Packing is a copy of ``B``
    (about one product's time), so it pays when ``B`` is used more than once. Falls back
    to :func:`products` where torch lacks the operators or they fail.
    """

    def __init__(self, B: np.ndarray, rows_hint: int):
        self._B = B
        self._packed = None
        if _ONEDNN is not None:
            try:
                weight = torch.from_numpy(np.ascontiguousarray(B, dtype=np.float32))
                self._packed = _ONEDNN[0](weight, max(1, rows_hint))
            except RuntimeError:
                self._packed = None

    def __call__(self, A: np.ndarray) -> np.ndarray:
        if self._packed is not None:
            a = torch.from_numpy(np.ascontiguousarray(A, dtype=np.float32))
            try:
                with torch.inference_mode():
                    return _ONEDNN[1](a, self._packed, None, "none", [], "").numpy()
            except RuntimeError:
                self._packed = None
        return products(A, self._B)
