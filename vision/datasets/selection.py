"""Seeded choices of categories and instances for the paper's protocol (section 5).

Policies are trained on 48 instances of 10 classes and tested on 143 instances
of 25 classes "with minimal overlap": the test draw prefers categories and
instances the training draw did not use, and takes shared ones only when the
dataset is too small to avoid them.

>>> cats = [f"c{i}" for i in range(6)]
>>> choose_categories(cats, 3, seed=1) == choose_categories(cats, 3, seed=1)
True
>>> sorted(set(choose_categories(cats, 4, seed=0, avoid=["c0", "c1"])) & {"c0", "c1"})
[]
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Protocol

import numpy as np

__all__ = ["choose_categories", "choose_instances", "protocol_instances"]


class _HasInstances(Protocol):
    @property
    def categories(self) -> tuple[str, ...]: ...

    def instances_of(self, category: str) -> tuple[str, ...]: ...


def _preferring(items: Sequence[str], avoid: set[str], rng: np.random.Generator) -> list[str]:
    """Items in random order, those not in ``avoid`` first."""
    fresh = [items[i] for i in rng.permutation(len(items)) if items[i] not in avoid]
    stale = [items[i] for i in rng.permutation(len(items)) if items[i] in avoid]
    return fresh + stale


def choose_categories(categories: Sequence[str], k: int, seed: int, avoid: Iterable[str] = ()) -> list[str]:
    """``k`` distinct categories drawn with ``seed``, preferring those not in ``avoid``; sorted."""
    categories = sorted(set(categories))
    if not 0 < k <= len(categories):
        raise ValueError(f"cannot choose {k} categories out of {len(categories)}")
    rng = np.random.default_rng([seed, 1])
    return sorted(_preferring(categories, set(avoid), rng)[:k])


def choose_instances(dataset: _HasInstances, k: int, categories: Sequence[str], seed: int,
                     avoid: Iterable[str] = ()) -> list[str]:
    """``k`` instances of ``categories``: at least one per category, spread as evenly as the
    dataset allows, preferring instances not in ``avoid``; in dataset order."""
    avoid = set(avoid)
    rng = np.random.default_rng([seed, 2])
    pools = {c: _preferring(dataset.instances_of(c), avoid, rng) for c in sorted(categories)}
    total = sum(len(p) for p in pools.values())
    if not len(pools) <= k <= total:
        raise ValueError(f"cannot choose {k} instances over {len(pools)} categories ({total} instances)")
    order = [sorted(pools)[i] for i in rng.permutation(len(pools))]
    chosen = [pools[c].pop(0) for c in order]  # one per category (pools list fresh ones first)
    for fresh_only in (True, False):  # then round-robin: fresh instances first, then any
        while len(chosen) < k:
            took = False
            for category in order:
                pool = pools[category]
                if len(chosen) < k and pool and (not fresh_only or pool[0] not in avoid):
                    chosen.append(pool.pop(0))
                    took = True
            if not took:
                break
    rank = {name: i for i, name in enumerate(n for c in sorted(pools) for n in dataset.instances_of(c))}
    return sorted(chosen, key=rank.__getitem__)


#: Spaces the test draws of successive folds apart (fold 0 is the seed's own draw).
_FOLD_STRIDE = 7919


def protocol_instances(dataset: _HasInstances, train_classes: int = 10, train_instances: int = 48,
                       test_classes: int = 25, test_instances: int = 143, seed: int = 0, fold: int = 0
                       ) -> tuple[list[str], list[str]]:
    """The training and the test instances of the paper's experiment, with minimal overlap.

    The training draw depends on ``seed`` only; each ``fold`` is another test draw
    (other categories and instances where the dataset has them), still avoiding the
    training ones.
    """
    if fold < 0:
        raise ValueError(f"fold must be at least 0, got {fold}")
    train_cats = choose_categories(dataset.categories, train_classes, seed)
    train = choose_instances(dataset, train_instances, train_cats, seed)
    test_seed = seed + 1 + _FOLD_STRIDE * fold
    test_cats = choose_categories(dataset.categories, test_classes, test_seed, avoid=train_cats)
    test = choose_instances(dataset, test_instances, test_cats, test_seed, avoid=train)
    return train, test
