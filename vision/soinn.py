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
    Off by default (see the ``denoise`` parameter for the measurements). When on: ESOINN's rule (delete nodes with two neighbours and density below ``c1 x`` mean, one
    neighbour and below ``c2 x`` mean, and isolated nodes), switchable, but a class never
    drops below ``min_class_nodes`` nodes: the spared nodes are the densest candidates.
    A class taught from a handful of views in one dialogue therefore survives.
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
Q13 what the memory does not know (ours; off by default, the paper has no such rule)
    Eq. (1)-(2) normalise over the known classes, so an input far from every node still
    gets a confident, often unanimous, vote (random noise: one class at 1.00). With
    ``unknown_beyond`` = k, a view whose eq. (3) distance to its nearest node exceeds k
    times the memory's own scale votes for no class; an object at least half of whose
    views are that far is unknown (label None, confidence 0). The scale,
    :attr:`LBSOINN.distance_scale_`, is the largest eq. (3) distance between two nodes,
    ``a (EU_max - EU_min) + b (CO_max - CO_min)``: it comes free with the bounds (Q2), and
    of the scales measured on the embedded world (the largest, the median and the mean
    nearest-node distance, the distance at which lessons of known classes arrive) the
    5% cut of unseen instances of taught classes was the steadiest multiple of it as the
    memory grew (0.25 to 0.42 from 2 to 30 classes taught). Cost: one dot product per view
    with its nearest node, which prediction already found.

Speed: learning works on mini-batches ("chunks", never crossing a period boundary).
A chunk's dot products with every node come from one matrix product (oneDNN's inner
product, ``vision._torch.products``); whenever a node is created or moved inside the chunk its
column is corrected from the chunk's own Gram matrix, which is exact because every move
is a convex combination of the node and the input. So the result does not depend on
``batch_size`` (up to float rounding). The per-input rules run compiled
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
version, hyper-parameters, input count, feature dimension, distance bounds, class
labels), ``weights`` (n, d) float32, ``labels`` (n,) int32 (index into the class list),
``wins``, ``points``, ``sum_eu``, ``sum_co``, ``periods`` (n,) float64, ``won`` (n,) bool,
``edges`` (e, 3) int64 rows ``[i, j, age]`` with ``i < j``.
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
from vision._torch import PackedRows, products

__all__ = ["DECISIONS", "FORMAT", "FORMAT_VERSION", "LBSOINN", "DataConversionWarning", "NotFittedError",
           "ObjectVote"]

#: How one image is labelled: eq. (1)'s most confident class, or the nearest node's label.
DECISIONS = ("confidence", "nearest")

FORMAT = "lbsoinn"
FORMAT_VERSION = 1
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
    for every input becoming a node. The kernel keeps ``P`` exact as nodes change."""

    def __init__(self, X: np.ndarray, W: np.ndarray, n: int):
        self.X = X = np.ascontiguousarray(X)
        self.sq = kernel.squared_norms(X)
        self.inv = 1.0 / np.maximum(np.sqrt(self.sq), 1e-30)
        self.Q = products(X, X)
        self.P = np.empty((len(X), n + len(X)), dtype=np.float32)
        if n:
            self.P[:, :n] = products(X, _rows_in_steps(W, n))[:, :n]


def _rows_in_steps(W: np.ndarray, n: int) -> np.ndarray:
    """The first ``n`` rows of ``W`` and up to ``_SHAPE_STEP - 1`` spare ones (finite: old
    nodes or zeros), for products whose extra columns are dropped. oneDNN builds a kernel
    for every new matrix shape (0.6 ms measured on 30 x 2100 x 1280); shapes that step
    in blocks repeat while the network grows a little, as it does with every lesson."""
    return W[: min(-(-n // _SHAPE_STEP) * _SHAPE_STEP, len(W))]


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
    denoise : bool, False
        Run the periodic denoising (ESOINN step 10b, with the class guard below). Off by
        default, a measured choice (Q7): in the supervised network an edge needs two
        winners of the input's own label, so most nodes stay isolated and ESOINN's rule
        deletes nearly all of them. On the embedded world (38 classes, 3 taught instances
        each) denoising kept 266 of 5447 nodes and unseen-object accuracy fell from 0.79 to
        0.68; on digits it fell from 94.8% to 90.2%.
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
    unknown_beyond : float or None, None
        Q13: a view farther from its nearest node than ``unknown_beyond`` x
        :attr:`distance_scale_` votes for no class in :meth:`classify_object`, and an object
        at least half of whose views are that far is unknown (label None, confidence 0).
        None or 0: off (the paper). :meth:`predict` and :meth:`predict_proba` are unchanged;
        :meth:`novelty` gives the distances in that unit.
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

    def __init__(
        self,
        *,
        lambda_: int = 200,
        age_max: int = 50,
        c1: float = 0.001,
        c2: float = 1.0,
        eta: float = 1.001,
        load_ratio: float = 3.0,
        denoise: bool = False,
        load_balance: bool = True,
        min_class_nodes: int = 3,
        distance_floor: float = 1e-12,
        batch_size: int = 256,
        decision: str = "confidence",
        unknown_beyond: float | None = None,
    ):
        self.lambda_ = lambda_
        self.age_max = age_max
        self.c1 = c1
        self.c2 = c2
        self.eta = eta
        self.load_ratio = load_ratio
        self.denoise = denoise
        self.load_balance = load_balance
        self.min_class_nodes = min_class_nodes
        self.distance_floor = distance_floor
        self.batch_size = batch_size
        self.decision = decision
        self.unknown_beyond = unknown_beyond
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
        return ("lambda_", "age_max", "c1", "c2", "eta", "load_ratio", "denoise", "load_balance",
                "min_class_nodes", "distance_floor", "batch_size", "decision", "unknown_beyond")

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
        if not real(self.distance_floor) or self.distance_floor <= 0:
            problems.append("distance_floor must be a number > 0")
        for name in ("denoise", "load_balance"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                problems.append(f"{name} must be True or False")
        if self.unknown_beyond is not None and (not real(self.unknown_beyond) or self.unknown_beyond < 0):
            problems.append("unknown_beyond must be None or a number >= 0")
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
        chunk = _Chunk(X, self._W, self._n)
        codes = np.asarray(labels, dtype=np.int64)
        i = 0
        while True:
            i, self._n, status = kernel.learn_chunk(
                self._W, self._sq, self._label, self._wins, self._points, self._sum_eu, self._sum_co, self._won,
                self._fresh, self._nbr, self._age, self._deg, self._bounds.values,
                chunk.X, chunk.sq, chunk.inv, chunk.Q, chunk.P,
                codes, i, self._n, self.alpha_, self.age_max, self._plain)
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
        W = self._W[: self._n]
        return _eu_co(W @ self._W[node], self._sq[node], self._sq[: self._n])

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
            for k in self._neighbours(r).tolist():  # the moved node's neighbours now see r
                row = self._nbr[k, : self._deg[k]]
                row[row == last] = r
        self._deg[last] = 0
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
        """The memory's own scale of distances: the largest eq. (3) distance between two
        nodes, ``a (EU_max - EU_min) + b (CO_max - CO_min)`` under the current bounds (0
        before two nodes exist). :meth:`novelty` is measured in this unit."""
        self._require_fitted()
        if not self._bounds.known:
            return 0.0
        a, b, _ = self._bounds.mix(self.alpha_)
        v = self._bounds.values
        return float(a * (v[1] - v[0]) + b * (v[3] - v[2]))

    def novelty(self, X: Any) -> np.ndarray:
        """Each sample's eq. (3) distance to its nearest node, in units of
        :attr:`distance_scale_` (1: as far as the two most distant nodes are from each other;
        at or below 0: closer than any two nodes). With a scale of 0 (one node) any sample
        not on the node is infinitely novel. NaN where no node is left."""
        self._require_fitted()
        X = self._check_X(X)
        if self._n == 0:
            return np.full(len(X), np.nan)
        return self._novelty(X, self._confidences(X)[1])

    def _novelty(self, X: np.ndarray, nearest: np.ndarray) -> np.ndarray:
        W = self._W[nearest]
        dots = np.einsum("ij,ij->i", X, W, dtype=np.float64)
        sq_x = np.einsum("ij,ij->i", X, X, dtype=np.float64)
        eu, co = _eu_co(dots, sq_x, self._sq[nearest].astype(np.float64))
        a, b, c = self._bounds.mix(self.alpha_)
        d = a * eu + b * co + c
        scale = self.distance_scale_
        if scale > 0:
            return d / scale
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(d > 1e-9, np.inf, 0.0)

    def _confidences(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        cache = self._prediction_cache(min(len(X), self.batch_size))
        a, b, c = self._bounds.mix(self.alpha_)
        out = np.empty((len(X), len(self._classes)))
        nearest = np.empty(len(X), dtype=np.int64)
        for start in range(0, len(X), self.batch_size):
            block = X[start : start + self.batch_size]
            sums, nearest[start : start + len(block)] = kernel.class_scores(
                cache.with_nodes(block), kernel.squared_norms(block), self._sq[: self._n], cache.inv_w,
                self._label[: self._n], len(self._classes), a, b, c, self.distance_floor)
            # eq. (1): mean inverse distance per class; a class without nodes scores 0
            # (denoising never empties a class, but a loaded file might)
            score = np.divide(sums, cache.sizes, out=np.zeros_like(sums), where=cache.sizes > 0)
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

        meta = npz_header(p, arrays, "meta", FORMAT, FORMAT_VERSION)
        missing = [k for k in (*_ARRAYS, "meta") if k not in arrays]
        if missing:
            raise fail(f"missing arrays: {', '.join(missing)}")
        try:
            net = cls(**meta["params"])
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
        return net
