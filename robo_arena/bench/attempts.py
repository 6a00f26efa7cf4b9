"""The attempts cost rule: every agent episode that ends without the task's success is charged.

Every episode of a learner's agent (a car, a predator, a robot) gets a number when it starts,
in the order episodes start; episodes that start together (one reset of a race of k cars, the
first step of several races of a batch) are numbered in slot order (agent order, then car
index). The cost of a solved run is the number of episodes numbered below the episode that
succeeded: every one of them either ended without success (a crash, a stall, a truncation, a
time limit, a reset before its end) or was still driving when the winner succeeded, which
the end of training truncates. Episodes a parallel method starts after its winner are never
charged, so the figure is the one the same episodes run one at a time would give: it does
not depend on how many run at once, nor on how slots are restarted. A run judged by
evaluation is solved between episodes: every training episode started by then is charged.
A run that is never solved is charged every episode it started. ``docs/tasks/cost.md`` gives
the rule with a worked example.
"""

from __future__ import annotations


class AttemptLedger:
    """Numbers agent episodes in start order and counts the ones that failed.

    ``started``: episodes numbered so far; ``failed``: episodes that have ended without
    success so far (the live figure shown while training); :meth:`charged` gives the rule's
    figure once the run has stopped.
    """

    def __init__(self):
        self.started = 0
        self.failed = 0

    def start(self, n: int) -> range:
        """Number ``n`` episodes starting now, in slot order."""
        numbers = range(self.started, self.started + n)
        self.started += n
        return numbers

    def fail(self, n: int = 1) -> None:
        """``n`` episodes ended without success."""
        self.failed += n

    def charged(self, winner: int | None) -> int:
        """The run's cost: the episodes numbered below ``winner`` (the number of the episode
        that succeeded), or every episode started when no episode is the winner (a run
        solved by evaluation, or not solved)."""
        return self.started if winner is None else winner
