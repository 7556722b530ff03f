"""The robot's visual memory: a supervised Load-Balancing SOINN (paper section 3.2).

:class:`LBSOINN` is an incremental classifier whose nodes carry class labels. Every
input either becomes a new node (it is novel, or its label disagrees with its nearest
node) or pulls its nearest node and that node's neighbours towards itself. Every
``lambda_`` inputs, overloaded nodes get a helper node (load balancing) and
low-density nodes are removed (denoising). New labels may appear at any time.

Example on two classes in the plane:

>>> import numpy as np
>>> X = np.array([[0, 0], [0, 1], [5, 5], [5, 6], [0, 0.5], [5, 5.5]], dtype=np.float32)
>>> y = ["a", "a", "b", "b", "a", "b"]
>>> net = LBSOINN(denoise=False).partial_fit(X, y)
>>> net.predict(np.array([[0.2, 0.3], [4.8, 5.9]])).tolist()
['a', 'b']
>>> net.classify_object(np.array([[0.1, 0.1], [0.0, 0.9], [5.1, 5.0]])).label
'a'

The maths, from Vanzo et al. (2018) eq. (1)-(3), the ESOINN paper (Shen, Ogura and
Hasegawa, Neural Networks 2007) and the public LB-SOINN port; ``shared/research/soinn.md``
has the derivations. Our answers to that note's open questions (section 11):

Q1 density point
    The linear point of the LB-SOINN port, ``p = 2 - mean D(winner, neighbours)``. It is
    the only form that stays exact when the distance bounds widen: we store per node the
    raw sums of the mean Euclidean and cosine distances and the number of points, and
    evaluate the density with the *current* bounds whenever it is needed, which is exactly
    the port's re-normalisation, at no per-step cost.
Q2 distance bounds
    ``EU_min/EU_max/CO_min/CO_max`` are taken over node pairs only (the paper: "between
    any two nodes in the network") and only ever widen: they are the extremes over every
    pair of nodes that existed after any learning step. Shrinking after deletions would
    rescale every distance at once (and the stored densities with it) for no gain in
    stability. They are kept incrementally, never with O(N^2) work: a new node's (input's
    or load balancing's) distances to all nodes come free with the search or cost one
    product; for a moving winner, the triangle inequality through the input selects the
    few nodes that could set a new minimum and convexity the few that could set a new
    maximum, and only those pairs are computed. The one approximation: a neighbour's
    1/(100 M) nudge is not checked against every node for a new minimum (see
    ``vision._soinn_kernel._widen_after_move`` for why).
Q3 load balancing
    Load is the win count ``M``. Every ``lambda_`` inputs the node with the largest ``M``
    is split if ``M > load_ratio x`` the mean of its class and it has a neighbour: a node
    is inserted halfway to its busiest neighbour, both loads decay by ``1 - 1/(2d)`` (the
    port's rule, one insertion per period). We also tried one split per class per period:
    on digits it added ten times the nodes and cost a point of accuracy, because an edge
    may span a gap and its midpoint then lands near another class.
Q4 neighbour learning rate
    ``1 / (100 M_winner)`` as in the ESOINN paper (the Python ports use the neighbour's
    own count, a deviation from the paper).
Q5 edges
    A new edge has age 0 (ESOINN paper); edges older than ``age_max`` are removed (ESOINN
    step 9; the port disabled it, so its graphs only ever gain edges).
Q6 labels
    A node keeps the label of the input that created it. An input whose label differs
    from its winner's is inserted as a new node; an edge joins the two winners only when
    both carry the input's label, so edges never cross classes.
Q7 denoising in interactive use
    On by default: ESOINN's rule (delete nodes with two neighbours and density below ``c1 x``
    mean, one neighbour and below ``c2 x`` mean, and isolated nodes), but a class never drops
    below ``min_class_nodes`` nodes: the spared nodes are the densest candidates, so a class
    taught from a handful of views in one dialogue survives. It works as ESOINN means it to
    only once edges form (Q14): with ESOINN's own thresholds most nodes of a supervised
    network stay isolated and the rule deleted nearly all of them (embedded world, 38
    classes, 3 instances each: 266 of 5447 nodes kept, unseen-object accuracy 0.79 -> 0.68).
    With ``threshold_scale`` 1.5 it removes the stray views' nodes and keeps the summary
    (robot's regime on the embedded world, 6 folds x 3 seeds, unseen objects after 3-5
    instances per category: 0.760 with denoising against 0.735 without and 0.747 for
    version 1's memory; nodes 6% of the views against 16% and 79%; instances it was
    taught, seen again: 0.938 against 0.945 and 0.955). Its cost is in low dimension:
    scikit-learn's digits (d = 64) fall from 94.8% (version 1) to 90.9% with 77 nodes
    (95.4% with 394 nodes at 1.5 without denoising), see ``benchmarks/soinn.py``.
Q8 feature extractor and d
    ``d`` is whatever the features have (1280 for EfficientNet-Lite0); ``eta = 1.001``
    (Vanzo), so at d = 1280 the Euclidean weight is ``1.001**-1280 = 0.278``.
Q9 D <= 0
    A query may be closer to a node than any two nodes are to each other, which makes
    ``D`` zero or negative. Threshold comparisons use ``D`` as it is (both sides shift
    alike); the inverse distance of eq. (1) floors ``D`` at ``distance_floor`` (1e-12),
    so an input on top of a node gives that node's class a confidence of about 1.
Q10 object vote
    Each view votes for its label (by default its most confident class, eq. 1-2; see the
    ``decision`` parameter); the object's label is the
    class with most votes, ties broken by the summed per-view confidences, and its
    confidence is its vote share (the paper: "normalising the number of images classified
    for any given class over the total number of images").
Q11 bootstrap
    The first two inputs become nodes whatever their labels: the similarity threshold
    needs two nodes to exist.
Q12 LB-SOINN's own denoising
    Not described anywhere we could read; we keep ESOINN's rule with the class guard.
Q13 what the memory does not know (ours; on by default, the paper has no such rule)
    Eq. (1)-(2) normalise over the known classes, so an input far from every node still
    gets a confident, often unanimous, vote (random noise: one class at 1.00). With
    ``unknown_beyond`` = k, a view whose cosine distance (eq. (3)'s CO) to its nearest node
    exceeds k times the memory's own scale votes for no class; an object at least half of
    whose views are that far is unknown (label None, confidence 0). The scale,
    :attr:`LBSOINN.distance_scale_`, is the mean cosine distance at which the inputs the
    memory learned met their nearest node: the kernel adds each input's distance, which the
    search has just computed, to a running sum (O(1) per input; two numbers saved with the
    memory). It is a property of what was learned, not of the node layout, so compaction
    (Q14) moves it little (8% on the synthetic stream of ``benchmarks/soinn.py``, and 5%
    over 100,000 views); it falls back where nothing arrived yet (one input: anything
    off its direction is unknown). Why the cosine part alone: noise, blank and black frames
    have feature norms like objects' (11-18 against 14), so the Euclidean part adds the
    same to both and halves the separation; measured on the embedded world, the cosine
    distance of an unseen instance of a taught class is at most 0.21 (95th percentile,
    object median), of an odd frame at least 0.37. Why this scale: of the scales tried (the
    largest node distance, the median, trimmed and geometric means of arrivals, a lesson's
    median arrival, the nodes' nearest-node distance) it tracked the unseen instances of
    taught classes best from one class taught to 38; in units of the largest node distance,
    version 1's scale, the cut had to fall between 0.43 (unseen instances of taught classes)
    and 0.51 (odd frames). k = 4.5: on the embedded world (19 of 38 categories taught, 1-5
    instances each, ``benchmarks/world.py``, 6 folds) at most 2.6% of unseen instances of
    taught classes are flagged in a round (5.3% at k = 4 after one instance, 3 folds),
    noise, blank, grey and black frames reach at least 6.4 in those memories, and of 741
    memories of one or two categories' first instances 2 let a blank frame through at 4.5
    (4.37 and 4.48: camera with cell_phone, cell_phone with food_jar, whose own views are
    spread, inflating the scale). Cost: one dot product per view with its nearest node,
    which prediction already found. :meth:`forget_class` keeps the sum (the forgotten
    inputs did arrive); a replay (``vision.eyes.Eyes.forget``) rebuilds it exactly.
Q14 similarity thresholds in high dimension (ours: ``threshold_scale``, 1.5)
    Why ESOINN's novelty test keeps nearly every view at d = 1280: an input becomes a node
    when it is beyond the threshold of either winner, T = its largest distance to a
    neighbour, or, isolated, to its nearest node. In high dimension the input, its winner
    and the second winner form a nearly equilateral triangle (embedded world, views of one
    object taught together: the second winner is only 1.13x farther than the first, median),
    so D(x, a2) against T(a2), itself about the distance between two views, is a coin flip
    biased to "beyond": of the inputs whose winner accepted them, 69% failed the second
    winner's test (77% where a2 was isolated). The inserted node is isolated (edges form
    only on an update), so its threshold stays a view-to-view distance and the next views
    fail the same way; the label rule (2% of insertions) and the first winner's test are
    not the cause. 80% of the views became nodes (96% on the issue's synthetic stream),
    denoising then deletes nearly all (Q7), and learning slows as N grows. The rule here is
    the same test with the thresholds scaled, ``D(x, a) > threshold_scale x T_a`` for either
    winner (with eq. (3)'s constant, so 1 is ESOINN exactly): at 1.5, 90% of the second
    winner's tests that failed pass. Measured on the embedded world (robot's regime: objects
    taught one at a time, 60 views each; 6 folds x 3 seeds): nodes 79% of the views at 1,
    35% at 1.25, 16% at 1.5, 10% with the second winner's test dropped instead, 6% at 1.5
    with denoising (Q7); unseen-object accuracy after 3-5 instances per category 0.747 at
    1, 0.735 at 1.5, 0.760 at 1.5 with denoising (1-NN on every view: 0.825; the
    nearest-node decision on the compact memory: 0.83). Learning at 24,000 synthetic
    views (``benchmarks/soinn.py``): 5-8x the rate (11,200 against 1,300 samples/s on a quiet
    moment of the shared 2-core Xeon), a tenth of the bytes (9.4 against 94.5 MB).

Q15 eq. (1) over a class's nearest nodes (ours: ``class_nodes``, 2)
    Eq. (1) averages the inverse distance over *all* of a class's nodes. A compact memory
    (Q14) keeps, per class, nodes of every instance taught, spread over the class's views,
    and the mean over all of them is diluted by the ones far from the image (the class
    with fewer or tighter nodes wins): on the embedded world an unseen object was named
    worse after 4 taught instances than after 3. With ``class_nodes`` = k the mean runs
    over the class's k nodes nearest the image; the rest of eq. (1)-(2) (inverse D,
    normalised over classes, a view's vote, the vote share as confidence) is unchanged,
    and None is the paper's rule. Measured (embedded world, ``benchmarks/world.py`` at
    its former 3 folds, unseen objects after 3/4/5 taught instances): all nodes
    0.719/0.693/0.763, k = 1 0.754/0.781/0.789, 2 0.772/0.798/0.798, 3 0.746/0.781/0.798,
    5 0.772/0.746/0.789, 8 0.737/0.772/0.781 (version 1's memory 0.754/0.746/0.754,
    1-NN over every view 0.807/0.825/0.825); seen instances 0.967 against 0.925. At 6
    folds 0.781/0.820/0.816 (all nodes 0.759/0.763/0.763, version 1 0.776/0.750/0.763,
    1-NN 0.820/0.846/0.855). Other teaching orders (3 folds, ``--seed`` 1 and 2): 0.781/
    0.798/0.789 and 0.711/0.772/0.798 against 0.728/0.772/0.781 and 0.702/0.746/0.781 with
    all nodes. The trust the dialogue sees does not suffer (6 folds: objects of
    never-taught classes trusted at 0.98: 0.111, against 0.126 with all nodes and 0.194
    for version 1's memory; unseen instances of taught classes wrongly trusted 0.0064
    against 0.0079 and 0.0083). k = 1 is not the nearest-node decision: the vote shares
    still come from eq. (2)'s normalised scores per view.

Speed: learning works on mini-batches ("chunks", never crossing a period boundary).
A chunk's dot products with every node come from one matrix product (oneDNN's inner
product, ``vision._torch.products``); whenever a node is created or moved inside the chunk its
column is corrected from the chunk's own Gram matrix, which is exact because every move
is a convex combination of the node and the input. So the result does not depend on
``batch_size`` (up to float rounding). Where the CPU multiplies bfloat16 natively (AMX,
AVX512-BF16) and the network has at least 512 nodes, that product is taken in bfloat16
against a copy of the node rows kept in bfloat16 (only rows changed since are converted
again), with a bound on every entry's error; the kernel makes an entry exact (one float32
dot product) only where the bound leaves a decision open, so the network learned is the
float32 one (``vision._soinn_search``; tested against the float32 search). Measured
(``benchmarks/soinn.py``, the shared 2-core Xeon at load 3-5): the robot's regime, 24,000
views, 21,900 samples/s against 19,100 with the float32 search (version 1's memory:
3,600); the long life, at 100,000 views (6,964 nodes), 7,200 against 3,250 (last
session's float32 code: 3,700). Learning's products run on one torch thread
(``one_torch_thread``): two threads lose at every small product's barrier when the cores
are shared. The per-input rules run compiled
(``vision._soinn_kernel``, numba): O(N) on the input's row plus O(degree x d) for the
winners' thresholds and the moves; an isolated winner's threshold (its nearest node)
comes from the chunk row while the node still sits on its input, else from probes (the
other winner and its neighbours) and then only the nodes a triangle-inequality bound
through the input cannot rule out. Node arrays grow by doubling; edges are fixed-width
rows of neighbour slots per node (widened when a node needs more), so neighbour lookups
are O(degree) and a deletion (swap with the last node) is O(degree + d). No node-by-node
Gram matrix is kept: its column updates alone cost more than the rest of a step
(measured). Prediction: one GEMM of the samples against the nodes, then one compiled pass sums each
class's inverse distances.

Saved format (``save``/``load``): a NumPy ``.npz`` archive (zip of ``.npy`` arrays, read
with ``allow_pickle=False``) holding ``meta`` (a JSON string: format ``"lbsoinn"``,
version 2, hyper-parameters, input count, feature dimension, distance bounds, class
labels, and ``arrivals``: ``[count, sum]`` of Q13's arrival distances), ``weights`` (n, d)
float32, ``labels`` (n,) int32 (index into the class list), ``wins``, ``points``, ``sum_eu``, ``sum_co``, ``periods`` (n,) float64, ``won`` (n,) bool,
``edges`` (e, 3) int64 rows ``[i, j, age]`` with ``i < j``. Version 1 files (no
``arrivals``, no ``threshold_scale``) are read and upgraded (:func:`_upgraded_params`,
:func:`_estimated_arrivals`); saving writes version 2.
"""

from __future__ import annotations

import io
import json
import math
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robotio.atomic import FormatError, atomic_write_bytes, npz_header, read_npz
from vision import _soinn_kernel as kernel
from vision._soinn_search import one_torch_thread, search_products, to_bfloat16, uses_bfloat16
from vision._torch import PackedRows, products

__all__ = ["DECISIONS", "FORMAT", "FORMAT_VERSION", "LBSOINN", "DataConversionWarning", "NotFittedError",
           "ObjectVote"]

#: How one image is labelled: eq. (1)'s most confident class, or the nearest node's label.
DECISIONS = ("confidence", "nearest")

FORMAT = "lbsoinn"
FORMAT_VERSION = 2
#: Versions :meth:`LBSOINN.load` reads (1: before the arrival scale of Q13; upgraded on load).
READABLE_VERSIONS = (1, 2)
#: Default similarity-threshold scale (Q14) and novelty cut (Q13); vision.config repeats them.
THRESHOLD_SCALE = 1.5
UNKNOWN_BEYOND = 4.5
#: Default nodes per class in eq. (1)'s mean (Q15); None: all of a class's nodes (the paper).
CLASS_NODES = 2
_ARRAYS = ("weights", "labels", "wins", "points", "sum_eu", "sum_co", "periods", "won", "edges")
# Neighbour slots per node to begin with (they double when a node needs more).
_DEGREE = 8
# Node counts are rounded up to a multiple of this in products with every node (see _rows_in_steps).
_SHAPE_STEP = 128


class NotFittedError(ValueError, AttributeError):
    """The network was used before it learned anything (``fit`` or ``partial_fit``).

    The same bases as scikit-learn's ``sklearn.exceptions.NotFittedError``, so ``except
    ValueError`` and ``except AttributeError`` catch it, and ``hasattr`` is False on a
    learned attribute of an unfitted network. vision never imports scikit-learn (it is a
    development dependency only); but when the process has imported it, what is raised is a
    subclass of both this class and scikit-learn's (see :func:`_sklearn_twin`), so
    ``except sklearn.exceptions.NotFittedError`` works too: whoever writes that clause has
    imported scikit-learn. ``except vision.soinn.NotFittedError`` always works.
    """


class DataConversionWarning(UserWarning):
    """Input converted to the expected form (a column-vector ``y`` ravelled); the twin of
    ``sklearn.exceptions.DataConversionWarning`` in the same way as :class:`NotFittedError`."""


_TWINS: dict[type, type] = {}


def _sklearn_twin(local: type) -> type:
    """``local``, or, once scikit-learn is imported, a subclass of it and of scikit-learn's
    class of the same name (created once). sklearn is looked up, never imported."""
    theirs = getattr(sys.modules.get("sklearn.exceptions"), local.__name__, None)
    if theirs is None:
        return local
    twin = _TWINS.get(local)
    if twin is None:
        twin = _TWINS[local] = type(local.__name__, (local, theirs), {"__module__": local.__module__,
                                                                       "__doc__": local.__doc__})
    return twin


def _not_fitted(what: str = "This LBSOINN instance") -> NotFittedError:
    return _sklearn_twin(NotFittedError)(
        f"{what} is not fitted yet. Call 'fit' or 'partial_fit' with appropriate arguments "
        "before using this estimator.")


@dataclass(frozen=True)
class ObjectVote:
    """An object's classification from its views (paper section 3.2, last paragraph)."""

    label: Any  # winning class, None when the memory is empty or the object is unknown (Q13)
    confidence: float  # vote share of ``label``: the object confidence the dialogue thresholds
    shares: dict[Any, float]  # vote share of every class that got a vote (of all views: sums to 1
    #                           less the share of views too far to vote, Q13; empty when None)


@dataclass
class _Prediction:
    """What prediction needs of an unchanged network (see ``LBSOINN._prediction_cache``)."""

    key: tuple[int, int]  # (network version, class count) it was made for
    sizes: np.ndarray  # nodes per class
    inv_w: np.ndarray  # 1 / |w| per node
    with_nodes: Any  # A -> A @ W.T over the nodes
    packed: bool = False  # with_nodes uses packed nodes


class _Memo:
    """A slot for what prediction caches (so that predicting leaves the network's
    attributes, ``vars(net)``, as they were: scikit-learn's checks ask that)."""

    __slots__ = ("prediction",)

    def __init__(self) -> None:
        self.prediction: _Prediction | None = None

    def __deepcopy__(self, memo: dict) -> _Memo:
        # a copy's network builds its own: the cache reads the nodes it was made from (a view
        # of this network's, packed for oneDNN) and would not follow the copy's changes
        return _Memo()


class _Bounds:
    """Widen-only extremes of the Euclidean and cosine distances between node pairs,
    ``values = [EU_min, EU_max, CO_min, CO_max]`` (the learning kernel folds into it)."""

    def __init__(self) -> None:
        self.values = np.array([math.inf, -math.inf, math.inf, -math.inf])

    @property
    def known(self) -> bool:
        return bool(self.values[0] <= self.values[1])

    def fold(self, eu: np.ndarray, co: np.ndarray) -> None:
        if eu.size:
            v = self.values
            v[0] = min(v[0], float(eu.min()))
            v[1] = max(v[1], float(eu.max()))
            v[2] = min(v[2], float(co.min()))
            v[3] = max(v[3], float(co.max()))

    def mix(self, alpha: float) -> tuple[float, float, float]:
        """Eq. (3) as ``D = a EU + b CO + c``; before any pair exists the bounds are 0."""
        return kernel.mix(self.values, alpha)

    def as_list(self) -> list[float] | None:
        return [float(v) for v in self.values] if self.known else None


def _label_value(v: Any) -> Any:
    """A label as a plain Python value; a float with an integral value (NumPy's class
    labels often are) is that integer."""
    v = v.item() if isinstance(v, np.generic) else v
    if isinstance(v, float) and v.is_integer():
        return int(v)
    return v


def _eu_co(dots: np.ndarray, sq_a: np.ndarray, sq_b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Euclidean and cosine distances from dot products and squared norms (broadcasting).

    A zero vector has no direction: its cosine distance to anything is taken as 1.
    """
    eu = np.sqrt(np.maximum(sq_a + sq_b - 2.0 * dots, 0.0))
    inv = 1.0 / np.maximum(np.sqrt(sq_a * sq_b), 1e-30)
    return eu, 1.0 - dots * inv


class _Chunk:
    """One mini-batch: its inputs, their squared and inverse norms, their Gram matrix
    ``Q`` and their dot products ``P`` with every node (one GEMM), with a column of room
    for every input becoming a node, and ``G``, the bound of each product's error (zero
    for float32 products; ``vision._soinn_search`` for bfloat16 ones, taken against
    ``nodes_bf16``, the network's bfloat16 copy of its rows). The kernel keeps ``P``
    exact as nodes change."""

    def __init__(self, X: np.ndarray, W: np.ndarray, sq: np.ndarray, n: int, nodes_bf16: Any = None):
        self.X = X = np.ascontiguousarray(X)
        self.sq = kernel.squared_norms(X)
        self.inv = 1.0 / np.maximum(np.sqrt(self.sq), 1e-30)
        self.Q = products(X, X)
        self.P = np.empty((len(X), n + len(X)), dtype=np.float32)
        self.G = np.zeros((len(X), n + len(X)), dtype=np.float32)
        if n:
            rows = _rows_in_steps(W, n)
            bound = search_products(X, self.sq, rows, sq[: len(rows)], self.P[:, :n], nodes_bf16)
            if bound is not None:
                self.G[:, :n] = bound


def _rows_in_steps(W: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` rows of ``W`` and up to ``_SHAPE_STEP - 1`` spare ones (finite: old
    nodes or zeros), for products whose extra columns are dropped. oneDNN builds a kernel
    for every new matrix shape (0.6 ms measured on 30 x 2100 x 1280); shapes that step
    in blocks repeat while the network grows a little, as it does with every lesson."""
    return W[: min(-(-n // _SHAPE_STEP) * _SHAPE_STEP, len(W))]


def _upgraded_params(params: dict[str, Any]) -> dict[str, Any]:
    """A version-1 file's parameters: ``threshold_scale``, which it predates, keeps the
    behaviour it was learned with (1); ``denoise`` stays as saved (switching it on would
    delete the isolated nodes such a memory is made of). ``unknown_beyond`` takes today's
    default: version 1's rule was off by default and measured in another unit (a share of
    the largest node distance), so neither null nor its numbers carry over, and the memory
    no longer trusts what it has never seen (Q13)."""
    params = dict(params)
    params.setdefault("threshold_scale", 1.0)
    params["unknown_beyond"] = UNKNOWN_BEYOND
    return params


def _estimated_arrivals(net: LBSOINN, block: int = 1024) -> tuple[float, float]:
    """[count, sum] of Q13's arrival distances for a version-1 memory, which did not keep
    them: each node's cosine distance to its nearest other node by eq. (3), as if it had
    arrived last (version 1 kept nearly every input as a node, so a node's nearest node
    stands for the node an input met). One pass of products of the nodes with themselves,
    in blocks, once per load of such a file."""
    n = net._n
    if n < 2:
        return 0.0, 0.0
    W, sq = net._W[:n], net._sq[:n].astype(np.float64)
    a, b, _ = net._bounds.mix(net.alpha_)
    total = 0.0
    for start in range(0, n, block):
        rows = slice(start, min(start + block, n))
        dots = products(W[rows], W).astype(np.float64)
        eu, co = _eu_co(dots, sq[rows, None], sq[None, :])
        d = a * eu + b * co
        d[np.arange(rows.stop - rows.start), np.arange(rows.start, rows.stop)] = np.inf
        total += float(co[np.arange(len(d)), d.argmin(axis=1)].sum())
    return float(n), total


class LBSOINN:
    """Supervised LB-SOINN with scikit-learn style incremental learning.

    Parameters (defaults and sources; see the module docstring for the reasons):

    lambda_ : int, 200
        Inputs between two periodic passes (load balancing, denoising). ESOINN paper,
        optdigits setting; also the LB-SOINN port's default.
    age_max : int, 50
        Edges older than this are removed. ESOINN paper (optdigits), LB-SOINN port.
    c1 : float, 0.001
        Denoising: a node with two neighbours is removed if its density is below
        ``c1 x`` the mean density. ESOINN paper.
    c2 : float, 1.0
        Denoising: the same for a node with one neighbour. ESOINN paper.
    eta : float, 1.001
        Eq. (3): the Euclidean term weighs ``eta**-d``, the cosine term the rest. Vanzo et al.
    load_ratio : float, 3.0
        A node is overloaded when its win count exceeds ``load_ratio x`` its class mean.
        LB-SOINN port.
    threshold_scale : float, 1.5
        The novelty test's similarity thresholds are multiplied by this: an input is a new
        node when ``D(x, a) > threshold_scale x T_a`` for either winner ``a`` (ours; 1 is
        ESOINN's test, which at d = 1280 keeps about 80% of an object's views as nodes; see
        Q14 for why and for the measurements).
    denoise : bool, True
        Run the periodic denoising (ESOINN step 10b, with the class guard below; Q7). With
        ``threshold_scale`` 1 most nodes of the supervised network stay isolated, and this
        deletes nearly all of them: turn it off there.
    load_balance : bool, True
        Run the periodic load balancing at all (LB-SOINN).
    min_class_nodes : int, 3
        Denoising never takes a class below this many nodes (ours; the papers delete
        isolated nodes outright, which erases a class taught in a single short dialogue).
    distance_floor : float, 1e-12
        ``D`` is floored at this before its inverse is taken in eq. (1) (ours; D <= 0 is
        possible, see Q9).
    batch_size : int, 256
        Inputs per mini-batch when learning, and rows per block when predicting. Changes
        speed and memory only, not the result.
    decision : "confidence" or "nearest", "confidence"
        How one image is labelled (by :meth:`predict`, and for the votes of
        :meth:`classify_object`). ``"confidence"``: the most confident class of eq. (1)-(2),
        the paper's rule ("the class that receives the highest normalised score is chosen
        as the classification result for that image"). ``"nearest"``: the label of the
        nearest node (ESOINN's and ASC's rule). :meth:`predict_proba` is eq. (1)-(2) either
        way, and the object confidence is the vote share either way. Measured (ours):
        nearest classifies better (digits, 4 stratified 70/30 splits, one pass: 98.4%
        against 94.3%, 1-NN 98.5%; embedded world, 2 folds, 5 taught instances per
        category: unseen objects 0.80 against 0.74, seen 1.00 against 0.95), because eq. (1)
        averages the inverse distance over all of a class's nodes. But its vote shares are
        worse to trust: an object of a class not yet taught gets unanimous nearest-node
        votes far more often, so with an adaptive threshold the robot trusts wrong labels
        and never learns them (48 training instances, a "lower while Acc_loc > 0.5" policy:
        4.0 wrongly trusted objects per pass against 0.2, Acc_loc 0.844 against 0.867). The
        robot's default is therefore the paper's rule; use nearest for plain classification.
    unknown_beyond : float or None, 4.5
        Q13: a view whose cosine distance to its nearest node exceeds ``unknown_beyond`` x
        :attr:`distance_scale_` votes for no class in :meth:`classify_object`, and an object
        at least half of whose views are that far is unknown (label None, confidence 0).
        None or 0: off (the paper). :meth:`predict` and :meth:`predict_proba` are unchanged;
        :meth:`novelty` gives the distances in that unit.
    class_nodes : int or None, 2
        Q15: eq. (1)'s mean inverse distance runs over each class's ``class_nodes`` nodes
        nearest the image (ours); None: over all of them (the paper's eq. (1)).
    Learned attributes: ``classes_`` (the column order of :meth:`predict_proba`: sorted by
    :meth:`fit`, in order of first sight by :meth:`partial_fit`), ``n_nodes_``,
    ``n_features_in_``, ``n_inputs_`` (inputs learned), ``bounds_``, ``nodes_``,
    ``node_labels_``, ``wins_``, ``alpha_``, and the methods ``edges_()`` and
    ``densities_()``. They exist once the network has learned a sample: before, reading
    one raises :class:`NotFittedError` (so ``hasattr`` is False), and so do
    :meth:`predict`, :meth:`predict_proba` and :meth:`classify_object`
    (:class:`vision.classifier.ObjectClassifier` answers "nothing known" instead).
    There is no randomness: the same inputs in the same order give the same network.

    scikit-learn conventions, kept without importing scikit-learn (a development dependency
    only): ``get_params``/``set_params``, ``sklearn.base.clone``, ``__sklearn_is_fitted__``,
    ``__sklearn_tags__`` (imports scikit-learn, which only scikit-learn calls), ``score``,
    ``partial_fit(X, y, classes=None)``, its input errors and messages;
    ``tests/test_soinn_sklearn.py`` runs its estimator checks and lists the exceptions.
    :meth:`forget_class` removes a class.
    """

    # True: an isolated node's threshold always from one pass over every node, no probes
    # or filter (the plain definition, which the tests compare the shortcuts with)
    _plain = False
    # how a chunk's products with the nodes are taken (vision._soinn_search): the network
    # learned is the same (to float32 rounding), only the time differs
    _search = "auto"

    def __init__(
        self,
        *,
        lambda_: int = 200,
        age_max: int = 50,
        c1: float = 0.001,
        c2: float = 1.0,
        eta: float = 1.001,
        load_ratio: float = 3.0,
        threshold_scale: float = THRESHOLD_SCALE,
        denoise: bool = True,
        load_balance: bool = True,
        min_class_nodes: int = 3,
        distance_floor: float = 1e-12,
        batch_size: int = 256,
        decision: str = "confidence",
        unknown_beyond: float | None = UNKNOWN_BEYOND,
        class_nodes: int | None = CLASS_NODES,
    ):
        self.lambda_ = lambda_
        self.age_max = age_max
        self.c1 = c1
        self.c2 = c2
        self.eta = eta
        self.load_ratio = load_ratio
        self.threshold_scale = threshold_scale
        self.denoise = denoise
        self.load_balance = load_balance
        self.min_class_nodes = min_class_nodes
        self.distance_floor = distance_floor
        self.batch_size = batch_size
        self.decision = decision
        self.unknown_beyond = unknown_beyond
        self.class_nodes = class_nodes
        self._check_params()
        self._reset()

    @classmethod
    def from_config(cls, config: Any, **overrides: Any) -> LBSOINN:
        """Build from a :class:`vision.config.SoinnConfig` (same field names)."""
        params = {name: getattr(config, name) for name in cls._param_names()}
        params.update(overrides)
        return cls(**params)

    @staticmethod
    def _param_names() -> tuple[str, ...]:
        return ("lambda_", "age_max", "c1", "c2", "eta", "load_ratio", "threshold_scale", "denoise", "load_balance",
                "min_class_nodes", "distance_floor", "batch_size", "decision", "unknown_beyond", "class_nodes")

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's parameters (scikit-learn's convention; ``deep`` changes
        nothing: no parameter is itself an estimator)."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> LBSOINN:
        """Change parameters (validated as by the constructor; nothing changes if one is
        bad); returns self. On a fitted network the new values apply from the next
        step; ``fit`` starts afresh with them."""
        unknown = sorted(set(params) - set(self._param_names()))
        if unknown:
            raise ValueError(f"Invalid parameter {unknown[0]!r} for estimator {type(self).__name__}. "
                             f"Valid parameters are: {sorted(self._param_names())!r}.")
        before = self.get_params()
        for name, value in params.items():
            setattr(self, name, value)
        try:
            self._check_params()
        except ValueError:
            for name, value in before.items():
                setattr(self, name, value)
            raise
        self._version += 1  # decision or distance parameters may change answers
        return self

    def __repr__(self) -> str:
        defaults = type(self)().get_params() if type(self) is LBSOINN else {}
        changed = [f"{k}={v!r}" for k, v in self.get_params().items() if k not in defaults or defaults[k] != v]
        return f"{type(self).__name__}({', '.join(changed)})"

    def __sklearn_is_fitted__(self) -> bool:
        """Fitted once it has learned a sample (scikit-learn's ``check_is_fitted`` asks this)."""
        return self._d is not None

    def __sklearn_tags__(self) -> Any:
        """scikit-learn's estimator tags (only scikit-learn calls this, so it may import it)."""
        from sklearn.utils import ClassifierTags, InputTags, Tags, TargetTags

        return Tags(estimator_type="classifier", target_tags=TargetTags(required=True),
                    classifier_tags=ClassifierTags(), input_tags=InputTags())

    def _require_fitted(self) -> None:
        if self._d is None:
            raise _not_fitted()

    def _check_params(self) -> None:
        """Every parameter's type and range; one ValueError naming every problem."""

        def integer(v: Any) -> bool:
            return isinstance(v, (int, np.integer)) and not isinstance(v, (bool, np.bool_))

        def real(v: Any) -> bool:
            return (integer(v) or isinstance(v, (float, np.floating))) and math.isfinite(v)

        problems = []
        for name in ("lambda_", "age_max", "batch_size"):
            if not integer(getattr(self, name)) or getattr(self, name) < 1:
                problems.append(f"{name} must be a positive integer")
        if not integer(self.min_class_nodes) or self.min_class_nodes < 0:
            problems.append("min_class_nodes must be an integer >= 0")
        for name in ("c1", "c2"):
            if not real(getattr(self, name)) or getattr(self, name) < 0:
                problems.append(f"{name} must be a number >= 0")
        if not real(self.eta) or self.eta <= 1.0:
            problems.append("eta must be a finite number > 1")
        if not real(self.load_ratio) or self.load_ratio <= 1.0:
            problems.append("load_ratio must be a number > 1")
        if not real(self.threshold_scale) or self.threshold_scale <= 0:
            problems.append("threshold_scale must be a number > 0")
        if not real(self.distance_floor) or self.distance_floor <= 0:
            problems.append("distance_floor must be a number > 0")
        for name in ("denoise", "load_balance"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                problems.append(f"{name} must be True or False")
        if self.unknown_beyond is not None and (not real(self.unknown_beyond) or self.unknown_beyond < 0):
            problems.append("unknown_beyond must be None or a number >= 0")
        if self.class_nodes is not None and (not integer(self.class_nodes) or self.class_nodes < 1):
            problems.append("class_nodes must be None or a positive integer")
        if not isinstance(self.decision, str) or self.decision not in DECISIONS:
            problems.append(f"decision must be one of {', '.join(DECISIONS)}, got {self.decision!r}")
        if problems:
            raise ValueError("LBSOINN: " + "; ".join(problems))

    # ------------------------------------------------------------------ state
    def _reset(self) -> None:
        self._d: int | None = None
        self._n = 0
        self._t = 0
        self._classes: list[Any] = []
        self._class_index: dict[Any, int] = {}
        self._bounds = _Bounds()
        # [count, sum] of every learned input's cosine distance to its nearest node (Q13)
        self._arrivals = np.zeros(2)
        self._alloc(0, 16)
        self._memo = _Memo()  # prediction's cache: its contents change, this attribute never
        self._version = 0  # bumped by every change of nodes or labels (invalidates caches)

    def _alloc(self, d: int, cap: int) -> None:
        self._W = np.zeros((cap, d), dtype=np.float32)
        self._sq = np.zeros(cap, dtype=np.float32)
        self._label = np.zeros(cap, dtype=np.int32)
        self._wins = np.zeros(cap)
        self._points = np.zeros(cap)
        self._sum_eu = np.zeros(cap)
        self._sum_co = np.zeros(cap)
        self._periods = np.zeros(cap)
        self._won = np.zeros(cap, dtype=bool)
        self._fresh = np.full(cap, -1, dtype=np.int64)  # chunk row a node still sits on, or -1
        # edges: row i's first _deg[i] slots hold i's neighbours and the edges' ages
        self._nbr = np.zeros((cap, _DEGREE), dtype=np.int32)
        self._age = np.zeros((cap, _DEGREE), dtype=np.int32)
        self._deg = np.zeros(cap, dtype=np.int32)
        self._drop_bf16()

    def _drop_bf16(self) -> None:
        """Forget the bfloat16 copy of the node rows (made again, whole, when next needed)."""
        self._bf16: Any = None  # torch bfloat16 (cap, d) for the learning search, or None
        self._synced = np.zeros(len(self._W), dtype=bool)  # rows whose copy matches _W

    def _nodes_bf16(self) -> Any:
        """The node rows in bfloat16 for the learning search (``vision._soinn_search``): made
        once, then only the rows changed since (``_synced`` cleared) converted again. Every
        change of a row of ``_W`` clears its flag: the kernel's inserts and moves, a split, a
        removal's swap; growing or reallocating the arrays drops the copy."""
        if self._bf16 is None:
            self._bf16 = to_bfloat16(self._W)
            self._synced[:] = True
        else:
            stale = np.flatnonzero(~self._synced)
            if stale.size:
                self._bf16[stale] = to_bfloat16(self._W[stale])
                self._synced[stale] = True
        return self._bf16

    _NODE_ARRAYS = ("_W", "_sq", "_label", "_wins", "_points", "_sum_eu", "_sum_co", "_periods", "_won", "_fresh",
                    "_nbr", "_age", "_deg")

    def _grow_degree(self, need: int | None = None) -> None:
        """Room for ``need`` neighbours per node (default: twice the present room)."""
        room = self._nbr.shape[1]
        need = 2 * room if need is None else need
        if need > room:
            for name in ("_nbr", "_age"):
                old = getattr(self, name)
                grown = np.zeros((len(old), need), dtype=old.dtype)
                grown[:, :room] = old
                setattr(self, name, grown)

    def _ensure_capacity(self, need: int) -> None:
        cap = len(self._W)
        if need <= cap:
            return
        new_cap = max(need, 2 * cap)
        for name in self._NODE_ARRAYS:
            old = getattr(self, name)
            grown = np.zeros((new_cap, *old.shape[1:]), dtype=old.dtype)
            if name == "_fresh":
                grown[:] = -1
            grown[:cap] = old
            setattr(self, name, grown)
        self._drop_bf16()

    # Learned attributes: before the network has learned anything, reading one raises
    # NotFittedError (an AttributeError), so hasattr() is False, as scikit-learn expects.
    @property
    def alpha_(self) -> float:
        """Weight of the Euclidean term of eq. (3), ``eta**-d``."""
        self._require_fitted()
        return float(self.eta ** (-self._d))

    @property
    def classes_(self) -> np.ndarray:
        """Known labels: the columns of :meth:`predict_proba` (see :meth:`fit` for the order)."""
        self._require_fitted()
        if self._classes and all(isinstance(c, str) for c in self._classes):
            return np.array(self._classes, dtype=str)
        if self._classes:
            return np.array(self._classes, dtype=np.int64)
        return np.array([], dtype=object)

    @property
    def n_nodes_(self) -> int:
        self._require_fitted()
        return self._n

    @property
    def n_features_in_(self) -> int:
        self._require_fitted()
        return self._d

    @property
    def n_inputs_(self) -> int:
        self._require_fitted()
        return self._t

    @property
    def bounds_(self) -> tuple[float, float, float, float] | None:
        """``(EU_min, EU_max, CO_min, CO_max)`` over node pairs, or None before two nodes."""
        self._require_fitted()
        b = self._bounds.as_list()
        return tuple(b) if b else None

    @property
    def nodes_(self) -> np.ndarray:
        """Node weights, (n_nodes_, d) float32 (a copy)."""
        self._require_fitted()
        return self._W[: self._n].copy()

    @property
    def node_labels_(self) -> np.ndarray:
        self._require_fitted()
        return self.classes_[self._label[: self._n]] if self._n else np.array([], dtype=object)

    @property
    def wins_(self) -> np.ndarray:
        self._require_fitted()
        return self._wins[: self._n].copy()

    def edges_(self) -> dict[tuple[int, int], int]:
        """Edges as ``{(i, j): age}`` with ``i < j`` (node indices as in :attr:`nodes_`)."""
        return self._edges()

    def _edges(self) -> dict[tuple[int, int], int]:
        out = {}
        for i in range(self._n):
            d = self._deg[i]
            for j, age in zip(self._nbr[i, :d].tolist(), self._age[i, :d].tolist(), strict=True):
                if i < j:
                    out[(i, j)] = age
        return out

    def densities_(self) -> np.ndarray:
        """Node densities ``h_i`` under the current distance bounds (soinn.md section 4)."""
        self._require_fitted()
        return self._densities()

    def _densities(self) -> np.ndarray:
        n = self._n
        a, b, c = self._bounds.mix(self.alpha_) if self._d else (0.0, 0.0, 0.0)
        points = self._points[:n]
        # sum over points of p = 2 - D(mean), D linear in the raw means: exact re-normalisation
        s = 2.0 * points - (a * self._sum_eu[:n] + b * self._sum_co[:n] + c * points)
        return s / np.maximum(self._periods[:n], 1.0)

    # ------------------------------------------------------------- validation
    def validate(self, X: Any, what: str = "X") -> np.ndarray:
        """``X`` as a C-contiguous float32 (n, d) array, or a clear error: not numeric
        (TypeError or ValueError as NumPy raises it), sparse (TypeError), complex, not 2-D,
        no features, NaN or infinity, or a feature count other than the one learned
        (ValueError). Zero rows pass (prediction answers nothing; learning refuses them)."""
        if hasattr(X, "tocsr") or type(X).__module__.startswith("scipy.sparse"):
            raise TypeError(f"{what}: sparse input is not supported by LBSOINN; pass a dense array "
                            "(X.toarray())")
        try:
            arr = np.asarray(X)
            if arr.dtype.kind == "c":
                raise ValueError(f"{what}: Complex data not supported")
            arr = arr.astype(np.float32, copy=False)
        except (TypeError, ValueError) as exc:
            if "Complex" in str(exc):
                raise
            raise type(exc)(f"{what} must be a numeric array: {exc}") from None
        if arr.ndim != 2:
            hint = (" Reshape your data either using array.reshape(-1, 1) if your data has a single "
                    "feature or array.reshape(1, -1) if it contains a single sample.") if arr.ndim == 1 else ""
            raise ValueError(f"{what} must be 2-D (samples x features), got shape {arr.shape}.{hint}")
        if arr.shape[1] == 0:
            raise ValueError(f"{what}: found array with 0 feature(s) (shape={arr.shape}) while a minimum "
                             "of 1 is required.")
        if self._d is not None and arr.shape[1] != self._d:
            raise ValueError(f"{what} has {arr.shape[1]} features, but LBSOINN is expecting {self._d} "
                             "features as input.")
        bad = ~np.isfinite(arr).all(axis=1)
        if bad.any():
            raise ValueError(f"{what} contains NaN or infinity (row {int(np.flatnonzero(bad)[0])})")
        return np.ascontiguousarray(arr)

    _check_X = validate

    def _check_samples(self, X: Any) -> np.ndarray:
        X = self.validate(X)
        if len(X) == 0:
            raise ValueError(f"X: found array with 0 sample(s) (shape={X.shape}) while a minimum of 1 is "
                             "required: nothing to learn.")
        return X

    def _labels(self, y: Any, n: int, known: bool = True) -> list[Any]:
        """The labels of ``y`` as Python strings or ints, validated (against the known
        classes' kind too when ``known``)."""
        if y is None:
            raise ValueError("LBSOINN requires y to be passed, but the target y is None")
        if isinstance(y, str):
            raw = [y]
        else:
            arr = np.asarray(y, dtype=object)
            if arr.ndim == 2 and arr.shape[1] == 1:
                warnings.warn(_sklearn_twin(DataConversionWarning)(
                    "A column-vector y was passed when a 1d array was expected. Please change the "
                    "shape of y to (n_samples,), for example using ravel()."), stacklevel=3)
                arr = arr.ravel()
            if arr.ndim != 1:
                raise ValueError(f"y must be a sequence of labels (1-D), got shape {arr.shape}")
            raw = arr.tolist()
        if len(raw) != n:
            raise ValueError(f"got {n} samples but {len(raw)} labels")
        labels = [_label_value(v) for v in raw]
        for label in labels:
            if isinstance(label, bool) or not isinstance(label, (str, int)):
                raise ValueError(f"Unknown label type: {label!r} (labels must be strings or integers)")
        kinds = {isinstance(label, str) for label in labels}
        if known:
            kinds |= {isinstance(c, str) for c in self._classes[:1]}
        if len(kinds) > 1:
            raise ValueError("labels must be all strings or all integers (this LB-SOINN knows "
                             f"{self._classes[:3]!r}..., got {labels[:3]!r}...)")
        return labels

    def _label_indices(self, labels: list[Any]) -> list[int]:
        """Class index of every (validated) label; new labels join ``classes_``."""
        out = []
        for label in labels:
            idx = self._class_index.get(label)
            if idx is None:
                idx = len(self._classes)
                self._classes.append(label)
                self._class_index[label] = idx
            out.append(idx)
        return out

    # ---------------------------------------------------------------- learning
    def partial_fit(self, X: Any, y: Any, classes: Any = None) -> LBSOINN:
        """Learn the samples ``X`` (n, d) with labels ``y`` (n,), in order; returns self.

        Labels never seen before are welcome at any time: they join :attr:`classes_` (and the
        columns of :meth:`predict_proba`) in order of first sight. ``classes`` (optional,
        scikit-learn's ``partial_fit`` convention, never required here) names labels to
        know first, in that order, before those of ``y``; a class named there but never
        taught has no node and scores 0. Bad input changes nothing.
        """
        X = self._check_samples(X)
        labels = self._labels(y, len(X))  # validate everything before changing anything
        named = [] if classes is None else self._labels(np.asarray(classes, dtype=object).ravel(),
                                                        np.size(classes))
        if {isinstance(c, str) for c in named + labels[:1]} - {isinstance(labels[0], str)}:
            raise ValueError("classes and y must be both strings or both integers")
        if self._d is None:
            self._d = X.shape[1]
            self._alloc(self._d, 16)
        self._label_indices(named)
        self._learn(X, self._label_indices(labels))
        return self

    def _learn(self, X: np.ndarray, labels: list[int]) -> None:
        with one_torch_thread():
            self._learn_chunks(X, labels)

    def _learn_chunks(self, X: np.ndarray, labels: list[int]) -> None:
        start = 0
        while start < len(X):
            # a chunk never crosses a period boundary, so periodic passes see a clean state
            size = min(self.batch_size, len(X) - start, self.lambda_ - self._t % self.lambda_)
            self._learn_chunk(X[start : start + size], labels[start : start + size])
            start += size
            if self._t % self.lambda_ == 0:
                self._periodic()

    def fit(self, X: Any, y: Any) -> LBSOINN:
        """Forget everything, then learn ``X`` in one pass; returns self.

        Unlike :meth:`partial_fit`, :attr:`classes_` comes out sorted (scikit-learn's
        convention for ``fit``). The same call twice gives the same network (there is no
        randomness). Bad input raises before anything is forgotten.
        """
        X = self._check_samples(X)
        labels = self._labels(y, len(X), known=False)
        self._reset()
        self._label_indices(sorted(set(labels)))
        return self.partial_fit(X, labels)

    def _learn_chunk(self, X: np.ndarray, labels: list[int]) -> None:
        self._ensure_capacity(self._n + len(X))
        chunk = _Chunk(X, self._W, self._sq, self._n,
                       self._nodes_bf16() if uses_bfloat16(self._search, self._n) else None)
        codes = np.asarray(labels, dtype=np.int64)
        i = 0
        while True:
            i, self._n, status = kernel.learn_chunk(
                self._W, self._sq, self._label, self._wins, self._points, self._sum_eu, self._sum_co, self._won,
                self._fresh, self._nbr, self._age, self._deg, self._bounds.values, self._synced,
                chunk.X, chunk.sq, chunk.inv, chunk.Q, chunk.P, chunk.G,
                codes, i, self._n, self.alpha_, self.age_max, self._plain,
                float(self.threshold_scale), self._arrivals)
            if status == kernel.DONE:
                break
            self._grow_degree()  # an edge needed a slot: room for twice the neighbours, then resume
        self._t += len(X)
        self._fresh[: self._n] = -1
        self._version += 1

    def _neighbours(self, node: int) -> np.ndarray:
        return self._nbr[node, : self._deg[node]]

    def _node_distances(self, node: int) -> tuple[np.ndarray, np.ndarray]:
        """EU and CO between node ``node`` and every node."""
        # oneDNN's product, not NumPy's matrix-vector one: OpenBLAS's threads beside torch's
        # took 13 ms for 1,800 nodes on the shared cores (measured), this well under 1 ms
        dots = products(self._W[node : node + 1], self._W[: self._n])[0]
        return _eu_co(dots, self._sq[node], self._sq[: self._n])

    # ---------------------------------------------------------- periodic pass
    def _periodic(self) -> None:
        if self.load_balance:
            self._balance_load()
        n = self._n
        self._periods[:n] += self._won[:n]
        self._won[:n] = False
        if self.denoise:
            self._remove_noise()
        self._version += 1

    def _balance_load(self) -> None:
        """Split the busiest node if it wins more than ``load_ratio`` x its class's mean."""
        n = self._n
        if n < 2:
            return
        wins = self._wins[:n]
        labels = self._label[:n]
        q = int(wins.argmax())
        if wins[q] > self.load_ratio * float(wins[labels == labels[q]].mean()) and self._deg[q]:
            f = max(self._neighbours(q).tolist(), key=lambda j: (self._wins[j], -j))  # busiest neighbour
            self._split(q, f, 1.0 - 1.0 / (2.0 * self._d))

    def _split(self, q: int, f: int, decay: float) -> None:
        self._ensure_capacity(self._n + 1)
        r = self._n
        self._W[r] = (self._W[q] + self._W[f]) * 0.5
        self._synced[r] = False
        self._sq[r] = kernel.squared_norms(self._W[r : r + 1])[0]
        self._label[r] = self._label[q]
        self._wins[q] *= decay
        self._wins[f] *= decay
        self._wins[r] = (self._wins[q] + self._wins[f]) / 2.0
        # density of r = mean of q's and f's, with one period: average their per-period sums
        for name in ("_points", "_sum_eu", "_sum_co"):
            arr = getattr(self, name)
            arr[r] = (arr[q] / max(self._periods[q], 1.0) + arr[f] / max(self._periods[f], 1.0)) / 2.0
        self._periods[r] = 1.0
        self._won[r] = False
        self._fresh[r] = -1
        # the edge q-f becomes q-r-f (new edges, age 0): r takes f's slot at q and q's at f
        for end, gone in ((q, f), (f, q)):
            slot = kernel.slot(self._nbr, self._deg, end, gone)
            self._nbr[end, slot] = r
            self._age[end, slot] = 0
        self._nbr[r, :2] = (q, f)
        self._age[r, :2] = 0
        self._deg[r] = 2
        self._n = r + 1
        eu, co = self._node_distances(r)
        keep = np.arange(self._n) != r
        self._bounds.fold(eu[keep], co[keep])

    def _remove_noise(self) -> None:
        """ESOINN denoising, except that no class drops below ``min_class_nodes`` nodes."""
        n = self._n
        if n == 0:
            return
        h = self._densities()
        mean_h = float(h.mean())
        deg = self._deg[:n]
        doomed = (deg == 0) | ((deg == 1) & (h < self.c2 * mean_h)) | ((deg == 2) & (h < self.c1 * mean_h))
        if not doomed.any():
            return
        labels = self._label[:n]
        need = np.maximum(self.min_class_nodes - np.bincount(labels[~doomed], minlength=len(self._classes)), 0)
        if need.any():
            # spare, per class, the densest doomed nodes (then the most used, then the oldest)
            cand = np.flatnonzero(doomed & (need[labels] > 0))
            cand = cand[np.lexsort((cand, -self._wins[cand], -h[cand], labels[cand]))]
            cls = labels[cand]
            first = np.searchsorted(cls, cls)  # position of each class's first candidate
            doomed[cand[np.arange(len(cand)) - first < need[cls]]] = False
        for r in np.flatnonzero(doomed)[::-1].tolist():  # descending: the last row is never doomed
            self._swap_remove(r)

    def _swap_remove(self, r: int) -> None:
        """Delete node ``r``: its edges go, and the last node takes its index."""
        for k in self._neighbours(r).tolist():
            kernel.unlink(self._nbr, self._age, self._deg, k, r)
        last = self._n - 1
        if r != last:
            for name in self._NODE_ARRAYS:
                arr = getattr(self, name)
                arr[r] = arr[last]
            self._synced[r] = False
            for k in self._neighbours(r).tolist():  # the moved node's neighbours now see r
                row = self._nbr[k, : self._deg[k]]
                row[row == last] = r
        self._deg[last] = 0
        # the vacated row becomes a spare one again: a node created there starts from zero
        # periods (the kernel sets every other field of a new node), as in a loaded network
        self._periods[last] = 0.0
        self._n = last

    # ---------------------------------------------------------------- forgetting
    def forget_class(self, label: Any) -> int:
        """Remove the class ``label``: all its nodes and their edges (edges never cross
        classes, so no other node loses an edge) and its column in :attr:`classes_`; the
        other classes keep their order. Returns the number of nodes removed; an unknown
        label raises KeyError. O(nodes of the class x (degree + d)).

        What stays: the other nodes exactly as they are, the input count, and the distance
        bounds (they only ever widen, see Q2), so the network is not the one that would have
        grown had the class never been taught (the inputs of that class also moved other
        classes' nodes' edges' ages and the periods). To undo one lesson exactly, replay the
        others into a fresh network (``vision.eyes.Eyes.forget`` does). Forgetting the last
        class leaves an unfitted network with the same parameters.
        """
        label = label.item() if isinstance(label, np.generic) else label
        index = self._class_index.get(label) if isinstance(label, (str, int)) and not isinstance(label, bool) else None
        if index is None:
            raise KeyError(f"LBSOINN knows no class {label!r}")
        doomed = np.flatnonzero(self._label[: self._n] == index)
        for r in doomed[::-1].tolist():  # descending: a moved last node is never one still to go
            self._swap_remove(r)
        n = self._n
        self._label[:n][self._label[:n] > index] -= 1
        del self._classes[index]
        self._class_index = {c: i for i, c in enumerate(self._classes)}
        self._version += 1
        if not self._classes:
            self._reset()
        return len(doomed)

    # -------------------------------------------------------------- prediction
    def _prediction_cache(self, rows: int) -> _Prediction:
        """What prediction needs of the nodes, kept until the network changes. The nodes
        are packed for oneDNN on the second use of an unchanged network: packing costs
        about one product."""
        cache = self._memo.prediction
        key = (self._version, len(self._classes))
        if cache is None or cache.key != key:
            n = self._n
            W = _rows_in_steps(self._W, n)
            cache = self._memo.prediction = _Prediction(
                key, np.bincount(self._label[:n], minlength=len(self._classes)).astype(np.float64),
                (1.0 / np.maximum(np.sqrt(self._sq[:n]), 1e-30)).astype(np.float32),
                lambda A: np.ascontiguousarray(products(A, W)[:, :n]))
        elif not cache.packed:
            cache.with_nodes, cache.packed = PackedRows(self._W[: self._n], rows), True
        return cache

    def predict_proba(self, X: Any) -> np.ndarray:
        """Confidence of eq. (1)-(2) per sample and class, columns in :attr:`classes_` order
        (all zero in the corner case of a network whose every node was denoised away)."""
        return self._judge(X)[0]

    def _judge(self, X: Any) -> tuple[np.ndarray, np.ndarray | None, np.ndarray | None]:
        """Eq. (1)-(2) confidences, each sample's label by ``decision`` (class indices;
        None when no node is left: only denoising with ``min_class_nodes=0`` does that)
        and each sample's nearest node (None likewise)."""
        self._require_fitted()
        X = self._check_X(X)
        if self._n == 0:
            return np.zeros((len(X), len(self._classes))), None, None
        proba, nearest = self._confidences(X)
        if self.decision == "nearest":
            return proba, self._label[nearest].astype(np.int64), nearest
        return proba, proba.argmax(axis=1), nearest

    @property
    def distance_scale_(self) -> float:
        """The memory's own scale of novelty: the mean cosine distance (eq. (3)'s CO) at which
        the inputs it learned met their nearest node (0 before a second input). Kept as a
        running sum while learning, O(1) per input, and saved with the memory. :meth:`novelty`
        is measured in this unit (Q13)."""
        self._require_fitted()
        count, total = self._arrivals
        return float(total / count) if count else 0.0

    def novelty(self, X: Any) -> np.ndarray:
        """Each sample's cosine distance to its nearest node (eq. (3)'s nearest), in units of
        :attr:`distance_scale_` (1: as far as a learned input typically was from the memory;
        ``unknown_beyond`` is the cut). With a scale of 0 (one input learned) any sample not in
        the node's direction is infinitely novel. NaN where no node is left."""
        self._require_fitted()
        X = self._check_X(X)
        if self._n == 0:
            return np.full(len(X), np.nan)
        return self._novelty(X, self._confidences(X)[1])

    def _novelty(self, X: np.ndarray, nearest: np.ndarray) -> np.ndarray:
        W = self._W[nearest]
        dots = np.einsum("ij,ij->i", X, W, dtype=np.float64)
        sq_x = np.einsum("ij,ij->i", X, X, dtype=np.float64)
        _, co = _eu_co(dots, sq_x, self._sq[nearest].astype(np.float64))
        scale = self.distance_scale_
        if scale > 0:
            novelty = co / scale
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                novelty = np.where(co > 1e-6, np.inf, 0.0)
        # a zero row has no direction: the eyes saw nothing (vision.preprocess.shows_nothing),
        # so it is infinitely far from everything, however wide the memory's own scale
        return np.where(sq_x > 0, novelty, np.inf)

    def _confidences(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cache = self._prediction_cache(min(len(X), self.batch_size))
        a, b, c = self._bounds.mix(self.alpha_)
        out = np.empty((len(X), len(self._classes)))
        nearest = np.empty(len(X), dtype=np.int64)
        for start in range(0, len(X), self.batch_size):
            block = X[start : start + self.batch_size]
            sums, nearest[start : start + len(block)] = kernel.class_scores(
                cache.with_nodes(block), kernel.squared_norms(block), self._sq[: self._n], cache.inv_w,
                self._label[: self._n], len(self._classes), a, b, c, self.distance_floor, self.class_nodes or 0)
            # eq. (1): mean inverse distance per class (over its class_nodes nearest nodes, Q15);
            # a class without nodes scores 0 (denoising never empties a class, but a loaded file might)
            sizes = cache.sizes if not self.class_nodes else np.minimum(cache.sizes, self.class_nodes)
            score = np.divide(sums, sizes, out=np.zeros_like(sums), where=sizes > 0)
            out[start : start + len(block)] = score / score.sum(axis=1, keepdims=True)
        return out, nearest

    def predict(self, X: Any) -> np.ndarray:
        """Each sample's class by ``decision`` (None where no node is left, see :meth:`predict_proba`)."""
        proba, labels, _ = self._judge(X)
        if labels is None:
            return np.full(len(proba), None, dtype=object)
        return self.classes_[labels]

    def score(self, X: Any, y: Any) -> float:
        """Accuracy of :meth:`predict` on ``X`` against the labels ``y``."""
        predicted = self.predict(X)
        truth = np.asarray(self._labels(y, len(predicted), known=False), dtype=object)
        return float(np.mean(predicted.astype(object) == truth)) if len(truth) else 0.0

    def classify_object(self, views: Any) -> ObjectVote:
        """Label an object from its views by voting (see Q10 in the module docstring).

        No views, or no node left, answer label None with confidence 0. With
        ``unknown_beyond`` set, a view whose :meth:`novelty` exceeds it votes for no class,
        and an object at least half of whose views are that far is unknown: label None, confidence
        0 (Q13)."""
        proba, labels, nearest = self._judge(views)
        if labels is None or nearest is None or len(proba) == 0:
            return ObjectVote(None, 0.0, {})
        if self.unknown_beyond:
            near = self._novelty(self._check_X(views), nearest) <= self.unknown_beyond
            if 2 * int(near.sum()) <= len(proba):
                return ObjectVote(None, 0.0, {})
            if not near.all():
                labels, support = labels[near], proba[near].sum(axis=0)
            else:
                support = proba.sum(axis=0)
        else:
            support = proba.sum(axis=0)
        votes = np.bincount(labels, minlength=proba.shape[1])
        winner = int(np.lexsort((-np.arange(len(votes)), support, votes))[-1])
        shares = votes / len(proba)  # of all views: a view too far to vote lowers every share
        return ObjectVote(self._classes[winner], float(shares[winner]),
                          {self._classes[k]: float(shares[k]) for k in np.flatnonzero(votes).tolist()})

    # ------------------------------------------------------------ persistence
    def save(self, path: str | Path) -> None:
        """Write the network to ``path`` (format in the module docstring), atomically."""
        buffer = io.BytesIO()
        np.savez(buffer, **self.to_arrays())
        atomic_write_bytes(path, buffer.getvalue())

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The saved format's arrays (module docstring), for embedding in another archive;
        :meth:`from_arrays` reads them back."""
        n = self._n
        edges = sorted(self._edges().items())
        meta = {
            "format": FORMAT,
            "version": FORMAT_VERSION,
            "params": self.get_params(),
            "n_inputs": self._t,
            "dim": self._d,
            "bounds": self._bounds.as_list(),
            "arrivals": [int(self._arrivals[0]), float(self._arrivals[1])],
            "classes": self._classes,
        }
        return {
            "meta": np.array(json.dumps(meta, allow_nan=False)),
            "weights": self._W[:n],
            "labels": self._label[:n],
            "wins": self._wins[:n],
            "points": self._points[:n],
            "sum_eu": self._sum_eu[:n],
            "sum_co": self._sum_co[:n],
            "periods": self._periods[:n],
            "won": self._won[:n],
            "edges": np.array([[i, j, age] for (i, j), age in edges], dtype=np.int64).reshape(-1, 3),
        }

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], source: str | Path = "<arrays>") -> LBSOINN:
        """A network from :meth:`to_arrays`'s arrays, validated; problems raise FormatError
        naming ``source`` (the file they came from)."""
        return cls._from_arrays(Path(source), arrays)

    @classmethod
    def load(cls, path: str | Path) -> LBSOINN:
        """Read a network written by :meth:`save`; anything malformed raises FormatError."""
        p = Path(path)
        return cls._from_arrays(p, read_npz(p, "an LB-SOINN file"))

    @classmethod
    def _from_arrays(cls, p: Path, arrays: dict[str, np.ndarray]) -> LBSOINN:
        def fail(msg: str) -> FormatError:
            return FormatError(f"{p}: {msg}")

        meta = npz_header(p, arrays, "meta", FORMAT, READABLE_VERSIONS)
        missing = [k for k in (*_ARRAYS, "meta") if k not in arrays]
        if missing:
            raise fail(f"missing arrays: {', '.join(missing)}")
        params = meta.get("params")
        if meta["version"] == 1 and isinstance(params, dict):
            params = _upgraded_params(params)
        try:
            net = cls(**params)
        except (TypeError, ValueError, KeyError) as exc:
            raise fail(f"bad parameters ({exc})") from None
        classes = meta.get("classes")
        if not isinstance(classes, list) or len(set(map(repr, classes))) != len(classes) or not (
                all(isinstance(c, str) for c in classes) or all(isinstance(c, int) and not isinstance(c, bool) for c in classes)):
            raise fail("'classes' must be a list of distinct strings or of distinct integers")
        W = arrays["weights"]
        n = len(W)
        dim = meta.get("dim")
        if dim is None and n:
            raise fail("nodes without a feature dimension")
        expected = {"weights": ((n, dim if dim is not None else W.shape[-1]), np.float32), "labels": ((n,), np.int32), "won": ((n,), np.bool_),
                    **{k: ((n,), np.float64) for k in ("wins", "points", "sum_eu", "sum_co", "periods")}}
        if n and (not isinstance(dim, int) or dim < 1):
            raise fail(f"bad feature dimension {dim!r}")
        for key, (shape, dtype) in expected.items():
            arr = arrays[key]
            if arr.dtype != dtype or arr.shape != shape:
                raise fail(f"'{key}' is {arr.dtype}{list(arr.shape)}, expected {np.dtype(dtype)}{list(shape)}")
            if arr.dtype.kind == "f" and not np.isfinite(arr).all():
                raise fail(f"'{key}' contains NaN or infinity")
        if n and (arrays["labels"].min() < 0 or arrays["labels"].max() >= len(classes)):
            raise fail("node labels out of range of 'classes'")
        edges = arrays["edges"]
        if edges.dtype != np.int64 or edges.ndim != 2 or edges.shape[1] != 3:
            raise fail(f"'edges' is {edges.dtype}{list(edges.shape)}, expected int64[e, 3]")
        if len(edges) and ((edges[:, 0] >= edges[:, 1]).any() or edges[:, 0].min() < 0
                           or edges[:, 1].max() >= n or edges[:, 2].min() < 0):
            raise fail("'edges' rows must be [i, j, age] with 0 <= i < j < n and age >= 0")
        bounds = meta.get("bounds")
        if bounds is not None and (not isinstance(bounds, list) or len(bounds) != 4
                                   or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in bounds)):
            raise fail("'bounds' must be null or four finite numbers")
        if bounds is None and n >= 2:
            raise fail("'bounds' missing for a network of two or more nodes")
        t = meta.get("n_inputs")
        if not isinstance(t, int) or t < 0:
            raise fail("'n_inputs' must be an integer >= 0")
        net._d = dim if n or isinstance(dim, int) else None
        if net._d is not None:
            net._alloc(net._d, max(16, n))
            net._W[:n] = W
            net._sq[:n] = kernel.squared_norms(W)
            for key in ("labels", "wins", "points", "sum_eu", "sum_co", "periods", "won"):
                getattr(net, "_label" if key == "labels" else f"_{key}")[:n] = arrays[key]
        net._n = n
        net._t = t
        net._classes = list(classes)
        net._class_index = {c: i for i, c in enumerate(classes)}
        if net._d is not None:
            degrees = np.bincount(edges[:, :2].ravel(), minlength=n)
            net._grow_degree(max(_DEGREE, int(degrees.max(initial=0))))
            for i, j, age in edges.tolist():
                for end, other in ((i, j), (j, i)):
                    slot = net._deg[end]
                    net._nbr[end, slot] = other
                    net._age[end, slot] = age
                    net._deg[end] = slot + 1
        if bounds is not None:
            net._bounds.values[:] = bounds
        arrivals = meta.get("arrivals")
        if meta["version"] == 1:
            net._arrivals[:] = _estimated_arrivals(net)
        elif (not isinstance(arrivals, list) or len(arrivals) != 2 or not isinstance(arrivals[0], int)
              or isinstance(arrivals[0], bool) or not 0 <= arrivals[0] <= t
              or not isinstance(arrivals[1], (int, float)) or not 0 <= arrivals[1] <= 2 * arrivals[0]):
            raise fail("'arrivals' must be [count, sum]: 0 <= count <= n_inputs, 0 <= sum <= 2 count")
        else:
            net._arrivals[:] = arrivals
        return net
