"""The learning search's products of a chunk with every node: float32, or bfloat16 with an
error bound where the CPU multiplies bfloat16 natively.

Learning spends most of its time in one product per chunk, the chunk's inputs against every
node (what the nearest-two search needs). On a CPU with AMX or AVX512-BF16 a bfloat16
product is about 7x faster than the float32 one (60 x 1920 x 1280: 0.8 against 5.4 ms,
measured on this project's shared 2-core Xeon), but it is not exact: each factor is rounded
to 8 significant bits and the result once more. Its error is bounded, though, and the
learning kernel (``vision._soinn_kernel.learn_chunk``) makes an entry exact (one float32
dot product) only where the bound leaves a decision open, so the network learned is the
float32 one (up to float32 rounding, as the products of different chunk sizes are).

The bound: with ``u = 2**-8`` (bfloat16's unit roundoff), inputs and nodes rounded
(``(1 + u)`` each), float32 accumulation of ``d`` terms (``1 + gamma_d``) and the result
rounded to bfloat16 (``1 + u``), ``|p~ - x.w| <= ((1+u)^3 (1+gamma_d) - 1) sum |x_k w_k|
<= c_d |x| |w|`` (Cauchy-Schwarz), taken here with a margin of 25%.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from vision._torch import products, torch

__all__ = ["MIN_NODES", "SEARCHES", "bfloat16_native", "error_factor", "one_torch_thread", "search_products",
           "to_bfloat16", "uses_bfloat16"]

#: How the chunk's products with the nodes are taken: "auto" (bfloat16 where native and the
#: network is large enough to gain), or one of the two always.
SEARCHES = ("auto", "float32", "bfloat16")
#: Below this many nodes "auto" keeps float32: the product is cheap, the bounds' checks are not free.
MIN_NODES = 512
_MARGIN = 1.25


@functools.cache
def bfloat16_native() -> bool:
    """Whether this CPU multiplies bfloat16 natively (its flags; unknown flags: no)."""
    from vision.autotune import probe_cpu

    cpu = probe_cpu()
    return cpu.flags is not None and cpu.bfloat16_native


def error_factor(d: int) -> float:
    """``c_d`` of the module docstring: a bfloat16 product's error over ``|x| |w|``."""
    u = 2.0**-8
    gamma = d * 2.0**-24 / (1.0 - d * 2.0**-24)
    return ((1.0 + u) ** 3 * (1.0 + gamma) - 1.0) * _MARGIN


def uses_bfloat16(search: str, n: int) -> bool:
    return search == "bfloat16" or (search == "auto" and n >= MIN_NODES and bfloat16_native())


def to_bfloat16(rows: np.ndarray) -> Any:
    """float32 rows as a torch bfloat16 tensor (round to nearest even)."""
    return torch.from_numpy(np.ascontiguousarray(rows)).to(torch.bfloat16)


def search_products(X: np.ndarray, sqx: np.ndarray, W: np.ndarray, sq: np.ndarray, out: np.ndarray,
                    nodes_bf16: Any = None) -> np.ndarray | None:
    """``(X @ W.T)[:, :k]`` into ``out`` (rows x k, float32), and the bound of each entry's
    error (None: float32 products, exact to rounding). ``sqx``, ``sq``: the rows' squared
    norms. With ``nodes_bf16`` (``W``'s rows, and maybe more, already in bfloat16) the
    product is taken in bfloat16 against those."""
    k = out.shape[1]
    if nodes_bf16 is None:
        out[:] = products(X, W)[:, :k]
        return None
    with torch.inference_mode():
        approx = torch.mm(to_bfloat16(X), nodes_bf16[: len(W)].t())
        torch.from_numpy(out).copy_(approx[:, :k])
    bound = np.sqrt(sqx, dtype=np.float32)[:, None] * (np.float32(error_factor(X.shape[1])) * np.sqrt(
        sq[:k], dtype=np.float32))[None, :]
    return bound


@contextmanager
def one_torch_thread() -> Iterator[None]:
    """torch's products on one thread inside the block (the calling thread's count; put back
    after). Learning's products are small (a lesson's 60 views against the nodes), and two
    threads meeting at every product's barrier lose when the cores are shared: on the
    project's 2-core Xeon under load 6, the robot's regime (lessons back to back) learned
    11,100 samples/s with two threads against 12,900 with one for the lessons (means of
    three interleaved runs each; 8,500 against 12,200 with torch on one thread throughout);
    with a classification (two threads) after every lesson, 6,500 either way."""
    before = torch.get_num_threads()
    if before == 1:
        yield
        return
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(before)
