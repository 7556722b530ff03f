"""Tutoring cost: what one tutor turn costs the tutor (paper section 4.1, eq. 8).

The paper prices four things a tutor may do in a turn: name the object
(*inform*, 5), confirm (*ack*, 0.5), reject (*reject*, 0.5) and correct a wrong
guess, i.e. reject and give the right label in the same turn (*correction*, 5).
A correction is one price, not reject + inform, so a turn costs at most one of
inform/correction plus the confirmations it carries. Questions, greetings and
silence cost nothing: the paper counts only the tutor's teaching effort.

>>> from dialogue.acts import parse_acts
>>> from dialogue.config import CostConfig
>>> c = CostConfig()
>>> turn_cost(parse_acts("inform(obj=apple)"), c), turn_cost(parse_acts("ack()"), c)
(5.0, 0.5)
>>> turn_cost(parse_acts("reject(); inform(obj=lime)"), c), turn_cost(parse_acts("ask(attr=obj)"), c)
(5.0, 0.0)
"""

from __future__ import annotations

from collections.abc import Iterable

from dialogue.acts import Act
from dialogue.config import CostConfig

__all__ = ["turn_cost"]


def turn_cost(acts: Iterable[Act], costs: CostConfig) -> float:
    """The cost of one tutor turn made of ``acts`` (eq. 8's four terms)."""
    names = [a.name for a in acts]
    informs = "inform" in names
    rejects = "reject" in names
    total = 0.0
    if informs and rejects:
        total += costs.correction  # "no, it is an apple": one correction, not two charges
    elif informs:
        total += costs.inform
    elif rejects:
        total += costs.reject
    if "ack" in names:
        total += costs.ack
    return total
