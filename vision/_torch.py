"""torch, loaded with the OpenMP setting every vision module wants.

OpenMP threads that spin while waiting collapse when the cores are shared (measured on a
busy 2-core machine: 3.1 images/s spinning, 11.6 passive). The setting must be made
before torch loads; an explicit setting in the environment wins.
"""

import os

import numpy as np

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import torch  # noqa: E402

__all__ = ["products", "torch"]


def products(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B.T`` for float32 C-contiguous NumPy arrays, through torch's GEMM, as NumPy.

    Used for the large products of the visual memory (a chunk's or an object's views
    against every node): torch's GEMM (MKL, its own two threads) ran them 1.5-2x faster
    than NumPy's OpenBLAS on this 2-core machine (30 x 2100 x 1280: 1.2-1.9 ms against
    3.0-3.3 ms on one BLAS thread, and 1.7-36 ms on two, which contend).
    """
    A = A if A.flags.writeable and A.flags.c_contiguous else np.array(A, order="C")
    B = B if B.flags.writeable and B.flags.c_contiguous else np.array(B, order="C")
    return torch.mm(torch.from_numpy(A), torch.from_numpy(B).t()).numpy()


# oneDNN's inner product (what torch.utils.mkldnn.MkldnnLinear calls): with the node
# matrix converted once, a 30 x 2100 x 1280 product took 1.19 ms against 1.55 ms for
# torch.mm (medians, interleaved, this 2-core machine). None where torch lacks it.
_MKLDNN_LINEAR = getattr(torch._C._nn, "mkldnn_linear", None) if torch.backends.mkldnn.is_available() else None


class PackedRows:
    """A fixed float32 matrix ``B`` (rows x d), converted once for repeated ``A @ B.T``.

    The conversion is a copy of ``B`` (0.7-2.7 ms for 2100 x 1280), so it pays only when
    ``B`` is used more than once; falls back to :func:`products` where oneDNN is missing.
    """

    def __init__(self, B: np.ndarray):
        self._B = B
        self._packed = None
        if _MKLDNN_LINEAR is not None:
            try:
                self._packed = torch.from_numpy(np.ascontiguousarray(B, dtype=np.float32)).to_mkldnn()
            except RuntimeError:
                self._packed = None

    def __call__(self, A: np.ndarray) -> np.ndarray:
        if self._packed is None:
            return products(A, self._B)
        a = torch.from_numpy(np.ascontiguousarray(A, dtype=np.float32))
        with torch.inference_mode():
            return _MKLDNN_LINEAR(a.to_mkldnn(), self._packed, None).to_dense().numpy()
