"""The experiment's statistics: means with 95% confidence intervals, ANOVA, post-hoc paired t-tests.

The paper compares FT, RT and RLT with a one-way ANOVA and post-hoc t-tests. Our
folds are paired (every setting meets the same instances in the same order in a
fold), so the post-hoc tests are paired t-tests (``scipy.stats.ttest_rel``), their
p-values corrected for the three comparisons with Holm's method
(``statsmodels.stats.multitest.multipletests``). Effect sizes stand beside the
p-values: eta squared for the ANOVA, Cohen's d_z (mean difference over the
standard deviation of the differences) for each pair.

>>> m, h = mean_ci([1.0, 2.0, 3.0])
>>> round(m, 3), round(h, 3)
(2.0, 2.484)
>>> result = compare({"A": [1.0, 1.1, 0.9, 1.2], "B": [2.0, 2.1, 1.8, 2.2]})
>>> result["anova"]["p"] < 0.001, result["pairs"]["A vs B"]["mean_difference"] < 0
(True, True)
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from itertools import combinations

import numpy as np
from scipy import stats

__all__ = ["compare", "mean_ci", "mean_ci_per_bin"]


def mean_ci(values: Sequence[float], level: float = 0.95) -> tuple[float, float]:
    """The mean and the half-width of its ``level`` confidence interval (Student's t; 0 for one value)."""
    x = np.asarray(values, dtype=float)
    if x.size == 0:
        raise ValueError("no values to average")
    mean = float(x.mean())
    if x.size < 2:
        return mean, 0.0
    sem = float(x.std(ddof=1)) / math.sqrt(x.size)
    return mean, float(stats.t.ppf(0.5 + level / 2, x.size - 1) * sem)


def mean_ci_per_bin(curves: Sequence[Sequence[float]], level: float = 0.95) -> tuple[list[float], list[float]]:
    """Per bin, the mean over curves (folds) and its CI half-width; curves must have one length."""
    lengths = {len(c) for c in curves}
    if len(lengths) != 1:
        raise ValueError(f"curves of different lengths {sorted(lengths)}: every fold must have the same bins")
    columns = np.asarray(curves, dtype=float).T
    pairs = [mean_ci(column, level) for column in columns]
    return [m for m, _ in pairs], [h for _, h in pairs]


def _finite(value: float) -> float | None:
    return None if value is None or not math.isfinite(value) else float(value)


def compare(groups: Mapping[str, Sequence[float]], paired: bool = True) -> dict:
    """One-way ANOVA across ``groups`` and post-hoc pairwise t-tests (Holm-corrected), with effect sizes.

    With ``paired`` the i-th values of every group belong together (one fold) and the
    pairwise tests are paired. Returns JSON-able numbers (None where a test is undefined,
    e.g. when every value is equal).
    """
    from statsmodels.stats.multitest import multipletests

    names = list(groups)
    data = [np.asarray(groups[n], dtype=float) for n in names]
    if len(names) < 2 or any(d.size < 2 for d in data):
        raise ValueError("need at least two groups of at least two values")
    if paired and len({d.size for d in data}) != 1:
        raise ValueError("paired groups need the same number of values")
    everything = np.concatenate(data)
    grand = everything.mean()
    ss_between = sum(d.size * (d.mean() - grand) ** 2 for d in data)
    ss_total = float(((everything - grand) ** 2).sum())
    with np.errstate(all="ignore"), warnings.catch_warnings():
        # nearly equal groups (FT's costs in every fold, say) make scipy warn; the p-value says it
        warnings.simplefilter("ignore", RuntimeWarning)
        f, p = stats.f_oneway(*data)
    anova = {"F": _finite(f), "p": _finite(p), "eta_squared": _finite(ss_between / ss_total) if ss_total else None,
             "df_between": len(data) - 1, "df_within": int(everything.size - len(data))}
    pairs: dict[str, dict] = {}
    raw = []
    for (a, x), (b, y) in combinations(zip(names, data, strict=True), 2):
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            test = stats.ttest_rel(x, y) if paired else stats.ttest_ind(x, y, equal_var=False)
        if paired:
            diff = x - y
            sd = diff.std(ddof=1)
            effect = diff.mean() / sd if sd > 0 else None
        else:
            pooled = math.sqrt((x.var(ddof=1) + y.var(ddof=1)) / 2)
            effect = (x.mean() - y.mean()) / pooled if pooled > 0 else None
        pairs[f"{a} vs {b}"] = {"mean_difference": float(x.mean() - y.mean()), "t": _finite(test.statistic),
                                "p": _finite(test.pvalue), "cohens_d": _finite(effect) if effect is not None else None}
        raw.append(test.pvalue)
    finite = [i for i, p_value in enumerate(raw) if math.isfinite(p_value)]
    if finite:
        adjusted = multipletests([raw[i] for i in finite], method="holm")[1]
        for i, q in zip(finite, adjusted, strict=True):
            pairs[list(pairs)[i]]["p_holm"] = float(q)
    for pair in pairs.values():
        pair.setdefault("p_holm", None)
    return {"anova": anova, "pairs": pairs, "paired": paired,
            "means": {n: float(d.mean()) for n, d in zip(names, data, strict=True)}}
