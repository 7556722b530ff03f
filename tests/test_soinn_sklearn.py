"""scikit-learn's own estimator checks on :class:`vision.soinn.LBSOINN`.

vision does not depend on scikit-learn (a development dependency only); the network
follows its conventions by hand (see ``LBSOINN.get_params``, ``__sklearn_tags__`` and
``vision.soinn.NotFittedError``). Two settings are checked: the defaults, and the
nearest-node decision with every periodic pass on (load balancing and denoising every 10
inputs, so the checks' small data sets run through them).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("sklearn")

from sklearn.base import clone  # noqa: E402
from sklearn.utils.estimator_checks import parametrize_with_checks  # noqa: E402

from vision.soinn import LBSOINN  # noqa: E402

#: Every check expected to fail, with the reason. (Checks that do not apply skip
#: themselves: the array-API check needs SCIPY_ARRAY_API, the pandas ones need pandas.)
EXPECTED_FAILURES = {
    # A bad robot configuration should fail when it is loaded, not at the first lesson of
    # a dialogue; scikit-learn recommends validating in fit.
    "check_do_not_raise_errors_in_init_or_set_params": "parameters are validated in __init__/set_params, by design",
    # oneDNN blocks its float32 products by batch size, and distances come from dot
    # products: one sample alone and in a batch agree to about 1e-6 relative, not the
    # check's absolute 1e-7 (it may pass by luck). test_answers_do_not_depend_on_the_batch
    # checks predict exactly and predict_proba to 1e-5.
    "check_methods_subset_invariance": "predict_proba is float32 arithmetic: batch-invariant to ~1e-6, not 1e-7",
}

#: Only with decision="nearest": a sample's label is its nearest node's while predict_proba
#: stays eq. (1)-(2), the paper's confidence (see LBSOINN's docstring), so they disagree on
#: some samples by design.
NEAREST_FAILURES = {
    "check_classifiers_train": "decision='nearest': predict is not argmax(predict_proba), by design",
}


def expected_failures(estimator: LBSOINN) -> dict[str, str]:
    return {**EXPECTED_FAILURES, **(NEAREST_FAILURES if estimator.decision == "nearest" else {})}

ESTIMATORS = [LBSOINN(), LBSOINN(decision="nearest", lambda_=10, denoise=True, min_class_nodes=1)]


with warnings.catch_warnings():  # LBSOINN follows BaseEstimator's conventions without inheriting it
    warnings.filterwarnings("ignore", "Estimator LBSOINN does not inherit from", UserWarning)
    checks = parametrize_with_checks(ESTIMATORS, expected_failed_checks=expected_failures)


@pytest.mark.filterwarnings("ignore:.*occurred during set_params.*:UserWarning")
@checks
def test_scikit_learn_estimator_checks(estimator, check):
    check(estimator)


def test_clone_copies_the_parameters_not_the_memory():
    net = LBSOINN(lambda_=20, decision="nearest").partial_fit([[0.0, 1.0], [1.0, 0.0]], ["a", "b"])
    copy = clone(net)
    assert copy.get_params() == net.get_params() and not hasattr(copy, "classes_")


@pytest.mark.parametrize("decision", ["confidence", "nearest"])
def test_answers_do_not_depend_on_the_batch(decision):
    rng = np.random.default_rng(0)
    X = rng.uniform(0, 3, (60, 5)).astype(np.float32)
    net = LBSOINN(decision=decision, lambda_=10).fit(X, X[:, 0].astype(int))
    full_labels, full_proba = net.predict(X), net.predict_proba(X)
    for _ in range(2):  # the second pass runs on packed nodes
        np.testing.assert_array_equal(np.concatenate([net.predict(X[i : i + 1]) for i in range(60)]), full_labels)
        by_row = np.vstack([net.predict_proba(X[i : i + 1]) for i in range(60)])
        np.testing.assert_allclose(by_row, full_proba, rtol=1e-5, atol=1e-9)
