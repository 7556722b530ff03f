"""The LB-SOINN's rules on hand-made 2-D data, its invariants, its file format, and a real learning curve."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from robotio.atomic import FormatError
from vision.config import SoinnConfig
from vision.soinn import LBSOINN, DataConversionWarning, NotFittedError


def pts(*rows: list[float]) -> np.ndarray:
    return np.array(rows, dtype=np.float32)


def plain(**kw) -> LBSOINN:
    """No periodic passes unless asked: the per-input rules alone."""
    return LBSOINN(**{"denoise": False, "load_balance": False, "lambda_": 10_000, **kw})


def blobs(seed: int, n: int, classes: int = 3, d: int = 2, spread: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-5, 5, (classes, d))
    y = rng.integers(0, classes, n)
    return (centres[y] + rng.normal(0, spread, (n, d))).astype(np.float32), y


# ----------------------------------------------------------------- the rules

def test_first_two_inputs_become_nodes_and_set_the_bounds():
    net = plain().partial_fit(pts([0, 0], [10, 0]), ["a", "a"])
    assert net.n_nodes_ == 2 and net.edges_() == {}
    eu_lo, eu_hi, co_lo, co_hi = net.bounds_
    assert eu_lo == eu_hi == pytest.approx(10.0)


def test_close_input_moves_winner_by_one_over_wins_and_neighbour_by_a_hundredth():
    net = plain().partial_fit(pts([0, 0], [10, 0], [1, 0]), ["a", "a", "a"])
    assert net.n_nodes_ == 2
    np.testing.assert_allclose(net.nodes_, [[0.5, 0], [10 + (1 - 10) / 200, 0]], atol=1e-6)
    assert net.wins_.tolist() == [2.0, 1.0]
    assert net.edges_() == {(0, 1): 0}  # same-label winners get an edge of age 0


def test_novel_input_and_label_mismatch_are_inserted():
    net = plain().partial_fit(pts([0, 0], [10, 0], [1, 0]), ["a"] * 3)
    net.partial_fit(pts([0, 30]), ["a"])  # far beyond both thresholds
    assert net.n_nodes_ == 3
    net.partial_fit(pts([0.5, 0.1]), ["b"])  # right next to an "a" node, but labelled b
    assert net.n_nodes_ == 4 and net.node_labels_.tolist() == ["a", "a", "a", "b"]
    np.testing.assert_allclose(net.nodes_[3], [0.5, 0.1])


def test_no_edge_between_winners_of_different_labels():
    net = plain().partial_fit(pts([0, 0], [3, 0]), ["a", "b"])
    net.partial_fit(pts([0.5, 0]), ["a"])  # winner a (updated), second winner b
    assert net.n_nodes_ == 2 and net.edges_() == {}
    assert net.nodes_[0, 0] == pytest.approx(0.25)


def test_edges_age_with_their_winner_and_expire_past_age_max():
    net = plain(age_max=2).partial_fit(pts([0, 0], [10, 0], [1, 0], [-10, 0]), ["a"] * 4)
    assert net.edges_() == {(0, 1): 0}
    ages = []
    for _ in range(3):  # node 0 wins with node 2 second: its edge to node 1 ages
        net.partial_fit(pts([-1, 0]), ["a"])
        ages.append(net.edges_().get((0, 1)))
    assert ages == [1, 2, None]
    assert (0, 2) in net.edges_()


def test_load_balancing_splits_an_overloaded_node_towards_its_busiest_neighbour():
    net = LBSOINN(denoise=False, lambda_=10, load_ratio=1.5)
    X = pts([0, 0], [1, 0], *[[0.05, 0]] * 8)
    net.partial_fit(X, ["a"] * 10)
    assert net.n_nodes_ == 3
    q, f, r = net.nodes_
    np.testing.assert_allclose(r, (q + f) / 2, atol=1e-6)
    assert set(net.edges_()) == {(0, 2), (1, 2)}  # q-f replaced by q-r-f
    wins = net.wins_
    assert wins[2] == pytest.approx((wins[0] + wins[1]) / 2)
    assert wins[0] == pytest.approx(9 * (1 - 1 / 4))  # decay 1 - 1/(2d), d = 2


def test_load_balancing_leaves_a_balanced_class_alone():
    net = LBSOINN(denoise=False, lambda_=10)
    net.partial_fit(pts([0, 0], [1, 0], *[[0.05, 0], [0.95, 0]] * 4), ["a"] * 10)
    assert net.n_nodes_ == 2


def test_denoising_removes_isolated_nodes_but_never_a_class_s_last_ones():
    X = pts([0, 0], [1, 0], *[[0.1, 0], [0.9, 0]] * 3, [20, 20], [-20, 20])
    y = ["a"] * 8 + ["b", "c"]
    kept = LBSOINN(lambda_=10, load_balance=False, denoise=True, min_class_nodes=1).partial_fit(X, y)
    assert sorted(kept.node_labels_.tolist()) == ["a", "a", "b", "c"]  # b and c: one node each, spared
    gone = LBSOINN(lambda_=10, load_balance=False, denoise=True, min_class_nodes=0).partial_fit(X, y)
    assert gone.node_labels_.tolist() == ["a", "a"]
    assert gone.classes_.tolist() == ["a", "b", "c"]  # labels stay known
    off = LBSOINN(lambda_=10, load_balance=False, denoise=False, min_class_nodes=0).partial_fit(X, y)
    assert off.n_nodes_ == 4


def test_denoising_waits_for_the_period():
    X = pts([0, 0], [1, 0], [20, 20])
    net = LBSOINN(lambda_=4, load_balance=False, denoise=True, min_class_nodes=0).partial_fit(X, ["a", "a", "b"])
    assert net.n_nodes_ == 3
    net.partial_fit(pts([0.1, 0]), ["a"])  # the 4th input closes the period
    assert "b" not in net.node_labels_.tolist()  # the isolated node went


def _eq3(net: LBSOINN, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Eq. (3) between the rows of A and B under the network's bounds, in float64."""
    A, B = A.astype(np.float64), B.astype(np.float64)
    lo_e, hi_e, lo_c, hi_c = net.bounds_
    eu = np.sqrt(np.maximum((A * A).sum(1)[:, None] + (B * B).sum(1)[None] - 2 * A @ B.T, 0))
    co = 1 - A @ B.T / np.outer(np.linalg.norm(A, axis=1), np.linalg.norm(B, axis=1))
    return net.alpha_ * (eu - lo_e) / (1 + hi_e - lo_e) + (1 - net.alpha_) * (co - lo_c) / (1 + hi_c - lo_c)


def _threshold(a: int, between: np.ndarray, edges: dict) -> float:
    """ESOINN's similarity threshold of node a from the node-to-node distances."""
    neighbours = [j for (i, j) in edges if i == a] + [i for (i, j) in edges if j == a]
    if neighbours:
        return float(between[a, neighbours].max())
    return float(np.delete(between[a], a).min())


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.5, 3.0])
def test_an_input_is_a_new_node_when_beyond_a_winner_s_scaled_threshold(scale):
    """Q14: D(x, a) > threshold_scale x T_a for either winner a (or a label unlike the
    winner's) makes x a node; T_a is a's largest D to a neighbour, or its smallest D to any
    node when it has none (ESOINN). Checked input by input against that definition."""
    X, y = manifolds(13, 160, 2, 24, 0.15)
    net = plain(threshold_scale=scale)
    decisions = []
    for k in range(len(X)):
        if k >= 2:
            W = net.nodes_
            d = _eq3(net, X[k : k + 1], W)[0]
            a1, a2 = np.argsort(d)[:2]
            between, edges = _eq3(net, W, W), net.edges_()
            expected = (net.node_labels_[a1] != y[k] or d[a1] > scale * _threshold(a1, between, edges)
                        or d[a2] > scale * _threshold(a2, between, edges))
        before = net.n_nodes_ if k else 0
        net.partial_fit(X[k : k + 1], y[k : k + 1])
        if k >= 2:
            decisions.append((net.n_nodes_ > before) == expected)
    assert all(decisions) and 5 < net.n_nodes_ < 150


def test_scaled_thresholds_absorb_the_views_that_esoinn_s_test_keeps():
    """Q14 measured in small: an object's correlated views in a high dimension, taught object
    by object. ESOINN's thresholds (scale 1) keep most views as nodes (83% here); 1.5 keeps
    about a third of that."""
    rng = np.random.default_rng(0)
    d, objects = 512, 12
    centres = rng.gamma(2, 0.25, (objects, d))
    turn = rng.normal(0, 0.08, (objects, 2, d))
    lessons = []
    for o in range(objects):
        angle = rng.uniform(0, 2 * np.pi, 60)
        views = centres[o] + np.cos(angle)[:, None] * turn[o, 0] + np.sin(angle)[:, None] * turn[o, 1]
        lessons.append(np.maximum(views + rng.normal(0, 0.04, (60, d)), 0).astype(np.float32))
    kept = {}
    for scale in (1.0, 1.5):
        net = LBSOINN(threshold_scale=scale, denoise=False)
        for o, views in enumerate(lessons):
            net.partial_fit(views, [o % 4] * 60)
        kept[scale] = net.n_nodes_ / (60 * objects)
    assert kept[1.0] > 0.6 and kept[1.5] < kept[1.0] / 2.5, kept


def test_the_arrival_scale_is_every_input_s_cosine_distance_to_its_nearest_node(tmp_path):
    """Q13's scale: the mean, over the inputs learned, of the cosine distance to the node
    nearest by eq. (3) when the input came; kept as it learns (any batch), saved, loaded."""
    X, y = manifolds(14, 240, 3, 16, 0.1)
    one = LBSOINN(lambda_=40, batch_size=1)
    arrivals = []
    for k in range(len(X)):
        if k:
            W = one.nodes_.astype(np.float64)
            nearest = W[np.argmin(_eq3(one, X[k : k + 1], W)[0])] if one.n_nodes_ > 1 else W[0]
            x = X[k].astype(np.float64)
            arrivals.append(1 - x @ nearest / (np.linalg.norm(x) * np.linalg.norm(nearest)))
        one.partial_fit(X[k : k + 1], y[k : k + 1])
    assert one.distance_scale_ == pytest.approx(np.mean(arrivals), rel=1e-4)
    many = LBSOINN(lambda_=40).partial_fit(X[:100], y[:100]).partial_fit(X[100:], y[100:])
    assert many.distance_scale_ == pytest.approx(one.distance_scale_, rel=1e-4)
    many.save(tmp_path / "m.npz")
    back = LBSOINN.load(tmp_path / "m.npz")
    assert back.distance_scale_ == many.distance_scale_
    more = manifolds(15, 50, 3, 16, 0.1)
    assert back.partial_fit(*more).distance_scale_ == many.partial_fit(*more).distance_scale_


# ----------------------------------------------------------------- invariants

def _pair_extremes(net: LBSOINN) -> tuple[float, float, float, float]:
    W = net.nodes_.astype(np.float64)
    i, j = np.triu_indices(len(W), 1)
    eu = np.linalg.norm(W[i] - W[j], axis=1)
    co = 1 - (W[i] * W[j]).sum(1) / (np.linalg.norm(W[i], axis=1) * np.linalg.norm(W[j], axis=1))
    return eu.min(), eu.max(), co.min(), co.max()


@pytest.mark.parametrize("seed", [0, 1])
def test_bounds_track_the_extremes_over_node_pairs(seed):
    X, y = blobs(seed, 300, spread=1.0)
    X += 8.0  # keep away from the origin so cosines are well conditioned
    net = LBSOINN(lambda_=50, denoise=False, load_ratio=2.0)
    seen = [np.inf, -np.inf, np.inf, -np.inf]
    for k in range(len(X)):
        net.partial_fit(X[k : k + 1], y[k : k + 1])
        if net.n_nodes_ >= 2:
            lo_e, hi_e, lo_c, hi_c = _pair_extremes(net)
            seen = [min(seen[0], lo_e), max(seen[1], hi_e), min(seen[2], lo_c), max(seen[3], hi_c)]
            got = np.array(net.bounds_)
            # float32 weights and dot products: distances agree to the rounding of the
            # squared norms, about sqrt(1e-7) times the norms (here ~10)
            np.testing.assert_allclose(got[1], seen[1], rtol=1e-4)  # maxima: exact
            np.testing.assert_allclose(got[3], seen[3], rtol=1e-4, atol=1e-6)
            # minima: widen-only, never below any pair seen, and at most a neighbour's
            # 1/(100 M) nudge above the smallest one (see _widen_after_move)
            assert seen[0] - 5e-3 <= got[0] <= seen[0] * 1.02 + 5e-3
            assert seen[2] - 1e-6 <= got[2] <= seen[2] * 1.05 + 1e-6


def test_mini_batches_give_the_same_network_as_one_input_at_a_time():
    X, y = blobs(3, 900, classes=4, d=8, spread=1.0)
    one = LBSOINN(batch_size=1, lambda_=100).partial_fit(X, y)
    many = LBSOINN(batch_size=128, lambda_=100).partial_fit(X, y)
    assert one.n_nodes_ == many.n_nodes_
    assert one.node_labels_.tolist() == many.node_labels_.tolist()
    assert one.edges_() == many.edges_()
    np.testing.assert_allclose(one.nodes_, many.nodes_, rtol=1e-5, atol=1e-5)


class _Unhurried(LBSOINN):
    """The plain definition: an isolated node's nearest node found by one pass over
    every node (no probes, no triangle filter)."""

    _plain = True


def manifolds(seed: int, n: int, classes: int, d: int, spread: float) -> tuple[np.ndarray, np.ndarray]:
    """CNN-like data: non-negative, each class a noisy 3-d manifold in d dimensions."""
    rng = np.random.default_rng(seed)
    centres, axes = rng.gamma(2, 0.25, (classes, d)), rng.normal(0, spread, (classes, 3, d))
    y = rng.integers(0, classes, n)
    X = centres[y] + np.einsum("nk,nkd->nd", rng.normal(0, 1, (n, 3)), axes[y]) + rng.normal(0, 0.02, (n, d))
    return np.maximum(X, 0).astype(np.float32), y


@pytest.mark.parametrize("d, spread, denoise", [(8, 0.3, False), (64, 0.05, True), (256, 0.02, False),
                                                (256, 0.1, False)])
def test_the_shortcuts_learn_exactly_the_plain_network(d, spread, denoise):
    """The probes and the triangle filter change nothing."""
    X, y = manifolds(5, 700, 6, d, spread)
    fast = LBSOINN(lambda_=50, denoise=denoise).partial_fit(X, y)
    slow = _Unhurried(lambda_=50, denoise=denoise).partial_fit(X, y)
    assert fast.n_nodes_ == slow.n_nodes_ and 10 < fast.n_nodes_ < 650  # both inserts and moves
    assert len(fast.edges_()) > 20 and (fast.densities_() > 0).any()
    assert fast.edges_() == slow.edges_()
    assert np.array_equal(fast.nodes_, slow.nodes_)
    assert fast.bounds_ == slow.bounds_


class _Bfloat16Search(LBSOINN):
    """Every chunk's products with the nodes taken in bfloat16 (made exact where it matters)."""

    _search = "bfloat16"


class _Float32Search(LBSOINN):
    _search = "float32"


@pytest.mark.parametrize("d, spread, denoise, batch", [(8, 0.3, False, 256), (64, 0.05, True, 60),
                                                       (256, 0.1, False, 256), (1280, 0.03, True, 60)])
def test_the_bfloat16_search_learns_the_float32_network(d, spread, denoise, batch):
    """The approximate products decide nothing: every entry that could change a decision
    (winners, distance bounds, triangle filters) is made exact first."""
    X, y = manifolds(5, 700, 6, d, spread)
    quick = _Bfloat16Search(lambda_=50, denoise=denoise, batch_size=batch).partial_fit(X, y)
    exact = _Float32Search(lambda_=50, denoise=denoise, batch_size=batch).partial_fit(X, y)
    assert 10 < exact.n_nodes_ < 650 and len(exact.edges_()) > 20  # both inserts and moves
    assert quick.n_nodes_ == exact.n_nodes_
    assert quick.edges_() == exact.edges_()
    np.testing.assert_allclose(quick.nodes_, exact.nodes_, rtol=1e-5, atol=1e-6)
    # the minima come from differences of near-equal squared norms and dot products, where
    # the float32 rounding of two ways of taking one product shows (at most 1e-4 here)
    np.testing.assert_allclose(quick.bounds_, exact.bounds_, rtol=1e-3, atol=1e-6)
    # the rounding of the approximate products is far from negligible: the test means something
    from vision._soinn_search import search_products, to_bfloat16

    approx = np.empty((60, len(X) - 60), dtype=np.float32)
    search_products(X[:60], (X[:60] ** 2).sum(1), X[60:], (X[60:] ** 2).sum(1), approx, to_bfloat16(X[60:]))
    assert np.abs(approx - X[:60] @ X[60:].T).max() > 1e-3 * np.abs(X[:60] @ X[60:].T).max()


@pytest.mark.parametrize("signed", [False, True])
def test_the_bfloat16_error_bound_holds(signed):
    from vision._soinn_search import search_products, to_bfloat16

    rng = np.random.default_rng(3)
    A = rng.gamma(0.5, 1.0, (64, 1280)).astype(np.float32) * (rng.choice([-1, 1], (64, 1280)) if signed else 1)
    B = rng.gamma(0.5, 1.0, (300, 1280)).astype(np.float32) * (rng.choice([-1, 1], (300, 1280)) if signed else 1)
    B[:10] = A[:10] * (1 + rng.normal(0, 1e-3, (10, 1280)))  # near copies: the cancellation case
    approx = np.empty((64, 300), dtype=np.float32)
    bound = search_products(A, (A**2).sum(1), B, (B**2).sum(1), approx, to_bfloat16(B))
    err = np.abs(approx.astype(np.float64) - A.astype(np.float64) @ B.T.astype(np.float64))
    assert (err <= bound).all()
    assert (bound < 0.02 * np.linalg.norm(A, axis=1)[:, None] * np.linalg.norm(B, axis=1)[None]).all()


def test_neighbour_rows_widen_when_a_node_needs_more(monkeypatch, tmp_path):
    """A node past its neighbour slots gets wider rows (learning or loading); nothing
    learned changes."""
    X, y = manifolds(3, 500, 4, 16, 0.2)
    wide = LBSOINN(lambda_=50).partial_fit(X, y)
    wide.save(tmp_path / "net.npz")
    monkeypatch.setattr("vision.soinn._DEGREE", 1)
    narrow = LBSOINN(lambda_=50).partial_fit(X, y)
    assert narrow._nbr.shape[1] > 1 and max(np.bincount(np.ravel(list(narrow.edges_())))) > 1
    assert narrow.edges_() == wide.edges_()
    assert np.array_equal(narrow.nodes_, wide.nodes_)
    loaded = LBSOINN.load(tmp_path / "net.npz")
    assert loaded.edges_() == wide.edges_()
    more_X, more_y = manifolds(4, 200, 4, 16, 0.2)
    assert loaded.partial_fit(more_X, more_y).edges_() == wide.partial_fit(more_X, more_y).edges_()


def _eq1(net, queries, k):
    """Eq. (1)-(2) in float64: each class's mean inverse D over its k nodes nearest the query
    (k None: all of them), normalised over the classes."""
    labels = net._label[: net.n_nodes_]
    inv = 1 / np.maximum(_eq3(net, queries, net.nodes_), net.distance_floor)
    score = np.stack([np.sort(inv[:, labels == cl], axis=1)[:, ::-1][:, :k].mean(axis=1)
                      for cl in range(len(net.classes_))], axis=1)
    return score / score.sum(axis=1, keepdims=True)


@pytest.mark.parametrize("k", [None, 1, 2, 5])
def test_eq1_averages_over_a_class_s_nearest_nodes_or_all(k):
    X, y = manifolds(2, 400, 4, 32, 0.1)
    net = LBSOINN(class_nodes=k, denoise=False).partial_fit(X, y)
    assert (np.bincount(net._label[: net.n_nodes_]) > 5).all()  # more nodes per class than k
    queries = manifolds(9, 40, 4, 32, 0.1)[0]
    expected = _eq1(net, queries, k)
    np.testing.assert_allclose(net.predict_proba(queries), expected, rtol=2e-4, atol=1e-6)
    if k is not None:  # the rule changes answers: it is not the all-node mean
        assert np.abs(expected - _eq1(net, queries, None)).max() > 1e-2


def test_an_unchanged_network_answers_the_same_when_its_nodes_are_packed():
    """The second query of an unchanged network goes through oneDNN's packed product."""
    X, y = manifolds(2, 300, 5, 64, 0.1)
    net = LBSOINN().partial_fit(X, y)
    queries = manifolds(9, 40, 5, 64, 0.1)[0]
    first = net.predict_proba(queries)  # plain GEMM
    again = net.predict_proba(queries)  # packed
    np.testing.assert_allclose(again, first, rtol=1e-4, atol=1e-7)
    assert (net.predict(queries) == net.classes_[first.argmax(axis=1)]).all()
    net.partial_fit(X[:10], y[:10])  # a change: plain again, then packed anew
    np.testing.assert_allclose(net.predict_proba(queries), net.predict_proba(queries), rtol=1e-4, atol=1e-7)


def test_same_inputs_same_network():
    X, y = blobs(4, 400)
    a = LBSOINN().partial_fit(X, y)
    b = LBSOINN().partial_fit(X, y)
    assert np.array_equal(a.nodes_, b.nodes_) and a.edges_() == b.edges_()


@given(st.integers(0, 10_000), st.integers(1, 40))
def test_probabilities_are_finite_and_sum_to_one(seed, n):
    X, y = blobs(seed, n, classes=3)
    net = LBSOINN(lambda_=7).partial_fit(X, y)
    queries = np.vstack([X, blobs(seed + 1, 5)[0], net.nodes_])  # nodes themselves: D <= 0
    proba = net.predict_proba(queries)
    assert proba.shape == (len(queries), len(net.classes_))
    assert np.isfinite(proba).all() and (proba >= 0).all()
    np.testing.assert_allclose(proba.sum(axis=1), 1.0, rtol=1e-9)
    assert set(net.predict(queries)) <= set(net.classes_)


def test_an_input_on_top_of_a_node_is_certain():
    net = plain().partial_fit(pts([0, 0], [0.5, 0], [10, 0]), ["a", "a", "b"])
    assert net.n_nodes_ == 3
    proba = net.predict_proba(pts([0, 0], [10, 0]))  # D <= 0: floored, not infinite
    assert proba[0, 0] > 0.999 and proba[1, 1] > 0.999


def test_distance_is_eq3_with_the_node_pair_bounds():
    net = plain().partial_fit(pts([1, 0], [3, 0], [1, 0.5]), ["a", "b", "a"])
    eu_lo, eu_hi, co_lo, co_hi = net.bounds_
    assert (eu_lo, eu_hi) == pytest.approx((0.5, np.hypot(2, 0.5)))
    alpha = 1.001**-2
    q = np.array([2.0, 1.0])
    expected = []
    for w in net.nodes_:
        eu = np.linalg.norm(q - w)
        co = 1 - q @ w / (np.linalg.norm(q) * np.linalg.norm(w))
        expected.append(alpha * (eu - eu_lo) / (1 + eu_hi - eu_lo) + (1 - alpha) * (co - co_lo) / (1 + co_hi - co_lo))
    inv = 1 / np.array(expected)
    score = np.array([(inv[0] + inv[2]) / 2, inv[1]])  # eq. (1): mean inverse distance per class
    np.testing.assert_allclose(net.predict_proba(q[None].astype(np.float32))[0], score / score.sum(), rtol=1e-4)


def test_learning_a_new_class_keeps_the_old_ones():
    X, y = blobs(5, 600, classes=4)
    old, new = y < 3, y == 3
    net = LBSOINN().partial_fit(X[old][:400], y[old][:400])
    before = (net.predict(X[old][400:]) == y[old][400:]).mean()
    net.partial_fit(X[new], y[new])
    assert net.classes_.tolist() == [*sorted(set(y[old][:400].tolist()), key=y[old].tolist().index), 3]
    after = (net.predict(X[old][400:]) == y[old][400:]).mean()
    assert after >= before - 0.02
    assert (net.predict(X[new]) == 3).mean() > 0.9


def test_classes_appear_in_order_of_first_sight_and_columns_follow():
    net = plain().partial_fit(pts([0, 0], [10, 10], [20, 0], [0.5, 0]), ["zebra", "apple", "mug", "zebra"])
    assert net.classes_.tolist() == ["zebra", "apple", "mug"]
    assert net.predict_proba(pts([20, 0.1])).argmax() == 2


# ------------------------------------------------------------------- voting

def two_classes() -> LBSOINN:
    return plain().partial_fit(pts([0, 0], [10, 0], [0, 0.5], [10, 0.5]), ["a", "b", "a", "b"])


def test_object_vote_share_is_the_confidence():
    net = two_classes()
    vote = net.classify_object(pts([0.1, 0], [0.2, 0], [9.9, 0]))
    assert vote.label == "a"
    assert vote.confidence == pytest.approx(2 / 3)
    assert vote.shares == pytest.approx({"a": 2 / 3, "b": 1 / 3})


def test_object_vote_tie_goes_to_the_more_confident_class():
    net = two_classes()
    vote = net.classify_object(pts([4.9, 0], [9.99, 0]))  # one view each; b's is near-certain
    assert vote.label == "b" and vote.confidence == 0.5


def test_nearest_decision_labels_an_image_by_its_nearest_node():
    # class "b" has one node next to the query and many far away: eq. (1) averages them
    # all and prefers "a"; the nearest node says "b"
    X = pts([0, 0], [0.05, 0], [10, 0], [10, 1], [11, 0], [11, 1], [1.0, 0])
    y = ["a", "a", "b", "b", "b", "b", "b"]
    q = pts([0.6, 0])
    paper = LBSOINN(denoise=False, load_balance=False).partial_fit(X, y)
    near = LBSOINN(denoise=False, load_balance=False, decision="nearest").partial_fit(X, y)
    assert np.array_equal(paper.nodes_, near.nodes_)
    assert paper.predict(q).tolist() == ["a"] and near.predict(q).tolist() == ["b"]
    np.testing.assert_array_equal(paper.predict_proba(q), near.predict_proba(q))  # eq. (1) either way
    vote = near.classify_object(np.repeat(q, 3, axis=0))
    assert vote.label == "b" and vote.confidence == 1.0
    with pytest.raises(ValueError, match="decision must be one of confidence, nearest"):
        LBSOINN(decision="closest")


def test_an_unfitted_network_raises_not_fitted_and_has_no_learned_attributes():
    net = LBSOINN()
    for method in (net.predict, net.predict_proba, net.classify_object):
        with pytest.raises(NotFittedError, match="not fitted yet"):
            method(pts([1, 2]))
    for name in ("classes_", "n_features_in_", "n_nodes_", "n_inputs_", "bounds_", "nodes_", "alpha_"):
        assert not hasattr(net, name), name
    assert not net.__sklearn_is_fitted__()
    net.partial_fit(pts([0, 0]), ["a"])
    assert net.__sklearn_is_fitted__() and net.n_features_in_ == 2 and net.classes_.tolist() == ["a"]


def test_not_fitted_is_also_scikit_learn_s_once_it_is_imported():
    exceptions = pytest.importorskip("sklearn.exceptions")
    with pytest.raises(exceptions.NotFittedError) as caught:
        LBSOINN().predict(pts([1, 2]))
    assert isinstance(caught.value, (NotFittedError, ValueError, AttributeError))


def test_get_and_set_params_follow_scikit_learn():
    net = LBSOINN(lambda_=50)
    assert net.get_params(deep=True)["lambda_"] == 50 and net.get_params(deep=False) == net.get_params()
    assert net.set_params(age_max=7, decision="nearest") is net and net.age_max == 7
    with pytest.raises(ValueError, match="Invalid parameter 'speed'"):
        net.set_params(speed=3)
    with pytest.raises(ValueError, match="eta must be"):
        net.set_params(age_max=9, eta=0.5)
    assert (net.age_max, net.eta) == (7, 1.001)  # a refused call changes nothing
    assert repr(net) == "LBSOINN(lambda_=50, age_max=7, decision='nearest')"
    assert repr(LBSOINN.from_config(SoinnConfig())) == "LBSOINN()"


def test_fit_starts_afresh_sorts_classes_and_is_idempotent():
    X, y = blobs(3, 120, classes=3)
    labels = np.array(["pear", "apple", "fig"])[y]
    net = LBSOINN(lambda_=40)
    net.partial_fit(*blobs(4, 50, classes=2))  # integer classes, forgotten by fit
    net.fit(X, labels)
    assert net.classes_.tolist() == ["apple", "fig", "pear"] and net.n_inputs_ == 120
    first = (net.nodes_, net.edges_(), net.predict_proba(X))
    net.fit(X, labels)
    assert np.array_equal(first[0], net.nodes_) and first[1] == net.edges_()
    np.testing.assert_array_equal(first[2], net.predict_proba(X))
    with pytest.raises(ValueError, match="NaN"):
        net.fit(np.full((2, 2), np.nan), ["a", "b"])
    assert net.n_inputs_ == 120  # a refused fit forgot nothing


def test_a_column_vector_y_is_ravelled_with_a_warning_other_2d_y_is_refused():
    X = pts([0, 0], [1, 1])
    with pytest.warns(DataConversionWarning, match="column-vector y"):
        net = LBSOINN().fit(X, np.array([["a"], ["b"]]))
    assert net.classes_.tolist() == ["a", "b"]
    with pytest.raises(ValueError, match="1-D"):
        LBSOINN().fit(X, np.array([["a", "b"], ["b", "a"]]))


def test_forget_class_removes_its_nodes_and_keeps_the_rest():
    X, y = blobs(5, 300, classes=3, d=4)
    net = LBSOINN(lambda_=50).partial_fit(X, y)
    before_labels = net.node_labels_.tolist()
    kept = [i for i, c in enumerate(before_labels) if c != 1]
    nodes, wins = net.nodes_[kept], net.wins_[kept]
    removed = net.forget_class(1)
    assert removed == before_labels.count(1) and net.classes_.tolist() == [c for c in net.classes_ if c != 1]
    assert 1 not in net.classes_.tolist() and net.n_nodes_ == len(kept)
    order = np.lexsort(nodes.T)  # swap removal reorders nodes: compare as sets of rows
    got = np.lexsort(net.nodes_.T)
    np.testing.assert_array_equal(net.nodes_[got], nodes[order])
    np.testing.assert_array_equal(net.wins_[got], wins[order])
    _check_graph(net)
    assert net.predict_proba(X).shape == (len(X), 2) and 1 not in net.predict(X).tolist()
    with pytest.raises(KeyError, match="no class 1"):
        net.forget_class(1)
    net.partial_fit(X[:30], y[:30])  # it learns on, and a forgotten class may come back
    assert net.classes_.tolist()[-1] == 1
    for c in net.classes_.tolist():
        net.forget_class(c)
    assert not net.__sklearn_is_fitted__()


# ------------------------------------------------------------- bad input

@pytest.mark.parametrize(
    ("X", "y", "message"),
    [
        (pts([0, np.nan]), ["a"], "NaN or infinity \\(row 0\\)"),
        (pts([0, 1], [np.inf, 0]), ["a", "a"], "row 1"),
        (pts([0, 1, 2]), ["a"], "X has 3 features, but LBSOINN is expecting 2 features as input"),
        (np.zeros(2, dtype=np.float32), ["a"], "must be 2-D.*Reshape your data"),
        (np.zeros((0, 2), dtype=np.float32), [], "0 sample"),
        (np.zeros((1, 2), dtype=complex), ["a"], "Complex data not supported"),
        (pts([0, 1]), ["a", "b"], "1 samples but 2 labels"),
        (pts([0, 1]), [1.5], "Unknown label type: 1.5"),
        (pts([0, 1]), None, "requires y"),
        (pts([0, 1]), [3], "all strings or all integers"),
    ],
)
def test_bad_input_is_refused_clearly(X, y, message):
    net = plain().partial_fit(pts([0, 0], [1, 1]), ["a", "b"])
    with pytest.raises(ValueError, match=message):
        net.partial_fit(X, y)
    assert net.n_nodes_ == 2 and net.classes_.tolist() == ["a", "b"]  # nothing half-learned


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="eta must be"):
        LBSOINN(eta=1.0)
    with pytest.raises(ValueError, match="lambda_ must be"):
        LBSOINN(lambda_=0)


def test_built_from_the_config_section():
    net = LBSOINN.from_config(SoinnConfig(lambda_=50, min_class_nodes=1))
    assert net.lambda_ == 50 and net.min_class_nodes == 1 and net.eta == 1.001


# ------------------------------------------------------------- save / load

@pytest.mark.parametrize("decision", ["confidence", "nearest"])
def test_save_load_round_trip_predicts_and_learns_identically(tmp_path, decision):
    X, y = blobs(6, 500, classes=4, d=5)
    net = LBSOINN(lambda_=64, decision=decision).partial_fit(X[:450], y[:450])
    net.save(tmp_path / "memory.npz")
    back = LBSOINN.load(tmp_path / "memory.npz")
    assert back.get_params() == net.get_params()
    # same labels; probabilities equal up to float32 rounding (BLAS may block a loaded,
    # exactly sized array differently from the grown one)
    np.testing.assert_array_equal(back.predict(X), net.predict(X))
    np.testing.assert_allclose(back.predict_proba(X), net.predict_proba(X), rtol=1e-4, atol=1e-6)
    net.partial_fit(X[450:], y[450:])
    back.partial_fit(X[450:], y[450:])
    assert np.array_equal(back.nodes_, net.nodes_) and back.edges_() == net.edges_()
    assert back.bounds_ == net.bounds_ and back.n_inputs_ == net.n_inputs_ == 500


def test_empty_network_round_trips(tmp_path):
    LBSOINN(age_max=9).save(tmp_path / "empty.npz")
    back = LBSOINN.load(tmp_path / "empty.npz")
    assert not back.__sklearn_is_fitted__() and back.age_max == 9


def _resave(path, **changes):
    with np.load(path, allow_pickle=False) as archive:
        arrays = {k: archive[k] for k in archive.files}
    arrays.update(changes)
    np.savez(path, **arrays)


@pytest.fixture
def saved(tmp_path):
    path = tmp_path / "m.npz"
    LBSOINN().partial_fit(*blobs(7, 100)).save(path)
    return path


def test_load_refuses_a_file_that_is_not_a_network(tmp_path):
    (tmp_path / "x.npz").write_text("hello")
    with pytest.raises(FormatError, match="not an LB-SOINN file"):
        LBSOINN.load(tmp_path / "x.npz")
    with pytest.raises(FormatError, match="file not found"):
        LBSOINN.load(tmp_path / "missing.npz")
    np.save(tmp_path / "array.npy", np.zeros(3))
    with pytest.raises(FormatError, match="not an .npz archive"):
        LBSOINN.load(tmp_path / "array.npy")


def test_load_refuses_nan_weights(saved):
    with np.load(saved) as archive:
        W = archive["weights"].copy()
    W[0, 0] = np.nan
    _resave(saved, weights=W)
    with pytest.raises(FormatError, match="'weights' contains NaN"):
        LBSOINN.load(saved)


def test_load_refuses_wrong_dtype_and_bad_edges(saved):
    with np.load(saved) as archive:
        W, edges = archive["weights"], archive["edges"].copy()
    _resave(saved, weights=W.astype(np.float64))
    with pytest.raises(FormatError, match="'weights' is float64"):
        LBSOINN.load(saved)
    _resave(saved, weights=W, edges=np.vstack([edges, [0, 10_000, 0]]))
    with pytest.raises(FormatError, match="'edges' rows"):
        LBSOINN.load(saved)


def test_load_refuses_another_version(saved):
    with np.load(saved) as archive:
        meta = str(archive["meta"]).replace('"version": 2', '"version": 99')
    _resave(saved, meta=np.array(meta))
    with pytest.raises(FormatError, match="version 99 is not supported"):
        LBSOINN.load(saved)


def _as_version_1(path, **params):
    """Rewrite a saved network as version 1 wrote it: no arrival scale, and no parameter
    version 1 did not have."""
    with np.load(path) as archive:
        meta = json.loads(str(archive["meta"]))
    meta["version"] = 1
    del meta["arrivals"]
    del meta["params"]["threshold_scale"]
    meta["params"].update(params)
    _resave(path, meta=np.array(json.dumps(meta)))


def test_a_version_1_file_loads_as_it_learned_and_no_longer_trusts_what_it_never_saw(tmp_path):
    """Version 1 had no arrival scale (Q13) and no threshold_scale (Q14): the file keeps the
    threshold it learned with, takes today's novelty rule with a scale estimated from its
    nodes, and is written back as version 2."""
    X, y = manifolds(11, 400, 4, 32, 0.1)
    net = LBSOINN(threshold_scale=1.0, denoise=False).partial_fit(X, y)
    net.save(tmp_path / "old.npz")
    _as_version_1(tmp_path / "old.npz", unknown_beyond=None)
    old = LBSOINN.load(tmp_path / "old.npz")
    assert old.threshold_scale == 1.0 and old.denoise is False and old.unknown_beyond == LBSOINN().unknown_beyond
    np.testing.assert_array_equal(old.nodes_, net.nodes_)
    assert old.predict(X).tolist() == net.predict(X).tolist()
    # the estimate: nearly every input of this memory is a node, so its nodes' nearest
    # nodes stand in for the inputs' arrivals
    assert net.n_nodes_ > 0.5 * len(X) and old.distance_scale_ == pytest.approx(net.distance_scale_, rel=0.5)
    assert old.classify_object(np.full((5, 32), 9.0, np.float32) * np.eye(32, dtype=np.float32)[0]).label is None
    old.save(tmp_path / "new.npz")
    with np.load(tmp_path / "new.npz") as archive:
        assert json.loads(str(archive["meta"]))["version"] == 2
    assert LBSOINN.load(tmp_path / "new.npz").distance_scale_ == old.distance_scale_
    # version 1's own novelty setting was in another unit (a share of the largest node distance)
    net.save(tmp_path / "chosen.npz")
    _as_version_1(tmp_path / "chosen.npz", unknown_beyond=0.4)
    assert LBSOINN.load(tmp_path / "chosen.npz").unknown_beyond == LBSOINN().unknown_beyond


def test_save_is_atomic_a_failed_write_keeps_the_old_file(saved, monkeypatch):
    import vision.soinn as soinn

    before = saved.read_bytes()

    def boom(*_args, **_kw):
        raise OSError("disk full")

    monkeypatch.setattr(soinn.np, "savez", boom)
    with pytest.raises(OSError):
        LBSOINN().partial_fit(*blobs(8, 20)).save(saved)
    assert saved.read_bytes() == before


# -------------------------------------------------------- a real data set

def test_learning_curve_on_digits():
    datasets = pytest.importorskip("sklearn.datasets")
    X, y = datasets.load_digits(return_X_y=True)
    rng = np.random.default_rng(0)
    order = rng.permutation(len(X))
    X, y = X[order].astype(np.float32), y[order]
    train, test = slice(0, 1300), slice(1300, None)
    net = LBSOINN(denoise=False)
    curve = []
    for stop in (100, 400, 1300):
        seen = getattr(net, "n_inputs_", 0)  # no learned attributes before the first lesson
        net.partial_fit(X[train][seen:stop], y[train][seen:stop])
        curve.append((net.predict(X[test]) == y[test]).mean())
    assert curve[0] < curve[1] <= curve[2] + 0.01
    assert curve[2] > 0.92


@pytest.mark.parametrize("onednn", [True, False])
def test_the_memory_products_are_float32_products(onednn, monkeypatch):
    """oneDNN's products (plain and packed) agree with float64 ones; so does the fallback."""
    from vision import _torch

    if not onednn:
        monkeypatch.setattr(_torch, "_ONEDNN", None)
    rng = np.random.default_rng(0)
    A, B = rng.random((30, 1280), dtype=np.float32), rng.random((700, 1280), dtype=np.float32)
    exact = A.astype(np.float64) @ B.T.astype(np.float64)
    for got in (_torch.products(A, B), _torch.PackedRows(B, 30)(A), _torch.PackedRows(B, 30)(A[:1])):
        assert got.dtype == np.float32
        np.testing.assert_allclose(got, exact[: len(got)], rtol=1e-5)


def _check_graph(net):
    """Edge rows: symmetric, no self-loops or repeats, same-label ends, ages in range."""
    n, labels = net.n_nodes_, net._label[: net.n_nodes_]
    for i in range(n):
        row = net._neighbours(i).tolist()
        assert len(row) == len(set(row)) and i not in row and all(0 <= j < n for j in row)
        for slot, j in enumerate(row):
            back = net._neighbours(j).tolist()
            assert i in back and net._age[j, back.index(i)] == net._age[i, slot]
            assert labels[i] == labels[j] and 0 <= net._age[i, slot] <= net.age_max
    assert (net._deg[n:] == 0).all()


@given(st.integers(0, 10_000), st.integers(2, 300), st.booleans(), st.booleans())
def test_the_graph_stays_consistent_and_the_shortcuts_exact_on_any_stream(seed, n, denoise, degenerate):
    """Random streams, with zero vectors and repeated inputs when ``degenerate``."""
    rng = np.random.default_rng(seed)
    X = rng.normal(0, 1, (n, 6)).astype(np.float32) * rng.choice([0.1, 1.0, 10.0])
    y = rng.integers(0, int(rng.integers(1, 5)), n)
    if degenerate:
        X[rng.random(n) < 0.1] = 0.0
        repeat = rng.random(n) < 0.2
        X[repeat] = X[0]
    fast = LBSOINN(lambda_=int(rng.integers(5, 60)), age_max=int(rng.integers(1, 30)), denoise=denoise)
    slow = _Unhurried(**fast.get_params())
    fast.partial_fit(X, y)
    slow.partial_fit(X, y)
    _check_graph(fast)
    assert fast.edges_() == slow.edges_() and np.array_equal(fast.nodes_, slow.nodes_)
    assert np.isfinite(fast.predict_proba(X)).all()


def test_spare_node_rows_never_reach_an_answer():
    """Products run over node counts rounded up to blocks; the spare rows' columns are dropped."""
    X, y = manifolds(6, 300, 4, 32, 0.1)
    net = LBSOINN().partial_fit(X, y)
    queries = manifolds(8, 20, 4, 32, 0.1)[0]
    before = net.predict_proba(queries)
    net._W[net.n_nodes_:] = 1e3  # finite rubbish past the last node
    net._version += 1
    np.testing.assert_array_equal(net.predict_proba(queries), before)
    more = manifolds(9, 100, 4, 32, 0.1)
    clean = LBSOINN().partial_fit(X, y).partial_fit(*more)
    assert net.partial_fit(*more).edges_() == clean.edges_()


def test_learning_leaves_the_caller_s_torch_threads_as_they_were():
    """Learning runs its products on one thread (vision._soinn_search.one_torch_thread) and
    puts the caller's count back, also when learning fails half way."""
    from vision._torch import torch

    before = torch.get_num_threads()
    try:
        torch.set_num_threads(2)
        X, y = manifolds(1, 200, 3, 16, 0.1)
        net = LBSOINN().partial_fit(X, y)
        assert torch.get_num_threads() == 2
        net._W = None  # a failure inside the learning loop
        with pytest.raises(TypeError):
            net.partial_fit(X[:5], y[:5])
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
