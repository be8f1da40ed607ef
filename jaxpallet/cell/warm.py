"""The warm-start rule: when an answer refined from a warm start (an atlas's prediction, a
neighbouring move planned before) may stand for the move's optimum, and why not.

One function decides (:func:`judge`), for the online planner and for a pallet's
transfers alike: an answer is accepted when it is within the limits (clear of the cell,
where there is one) and no more than ``accept`` above the energy the atlas predicts for
the move (where it predicts one). Otherwise the caller falls back (the pallet to the full
search; the online planner, which must answer within its deadline, to the best answer it
has, flagged, and improves the move off its caller's path), and the verdict says why, in
a :class:`Verdict` and in words.
"""

from __future__ import annotations

import dataclasses

from jaxpallet.records import RunRecord, Verdict


@dataclasses.dataclass(frozen=True)
class Decision:
    """What :func:`judge` decided: the verdict, the answer's excess over the prediction
    (relative; None: no prediction) and the reason in words (empty when accepted)."""

    verdict: Verdict
    excess: float | None = None
    reason: str = ""

    @property
    def accepted(self) -> bool:
        return self.verdict is Verdict.ACCEPTED


NO_CANDIDATE = Decision(Verdict.NO_CANDIDATE, reason="the first move of its leg")
OUTSIDE = Decision(Verdict.OUTSIDE, reason="outside the atlas's region")


def judge(record: RunRecord, predicted: float | None, accept: float) -> Decision:
    """The verdict on a warm answer's record: within the limits, and at most ``accept``
    (relative) above ``predicted`` (J; None: no prediction to hold it to)."""
    excess = None if predicted is None else record.total / predicted - 1.0
    if not record.feasible:
        return Decision(Verdict.BREAKS_LIMIT, excess, f"the warm answer breaks {record.limits.worst.describe()}")
    if excess is not None and excess > accept:
        return Decision(Verdict.ABOVE_PREDICTION, excess, f"the warm answer is {100 * excess:.2f}% above the atlas's prediction")
    return Decision(Verdict.ACCEPTED, excess)


__all__ = ["NO_CANDIDATE", "OUTSIDE", "Decision", "Verdict", "judge"]
