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

A cost budget ``C`` (``robo-arena bench --cost-budget C``) stops a run as soon as its cost can
no longer come out below ``C`` (:meth:`AttemptLedger.cost_budget_spent`): a run judged during training
once ``C`` episodes have started and none numbered below ``C`` is still running (a later winner
would be charged ``C`` or more), a run judged by evaluation once ``C`` episodes have started.
A success by an episode numbered ``C`` or above (while lower ones were still running) is
censored as well. Failures of episodes numbered above a running one do not count against it,
so the stop does not depend on how many episodes run at once either: a run is censored at
``C`` exactly when the same episodes run one at a time would be.
"""

from __future__ import annotations


class AttemptLedger:
    """Numbers agent episodes in start order and counts the ones that failed.

    ``started``: episodes numbered so far; ``failed``: episodes that have ended without
    success so far (the live figure shown while training); :meth:`charged` gives the rule's
    figure once the run has stopped.
    """

    def __init__(self, cost_budget: int | None = None):
        self.started = 0
        self.failed = 0
        self.cost_budget = cost_budget
        self._running_below_budget: set[int] = set()  # running episodes numbered below cost_budget

    def start(self, n: int) -> range:
        """Number ``n`` episodes starting now, in slot order."""
        numbers = range(self.started, self.started + n)
        self.started += n
        if self.cost_budget is not None:
            self._running_below_budget.update(numbers[:max(0, self.cost_budget - numbers.start)])
        return numbers

    def fail(self, numbers) -> None:
        """The episodes numbered ``numbers`` ended without success."""
        numbers = list(numbers)
        self.failed += len(numbers)
        self._running_below_budget.difference_update(numbers)

    def cost_budget_spent(self, winner: int | None, judged_by_evaluation: bool = False) -> bool:
        """Whether the run's cost can no longer come out below ``cost_budget`` (module
        docstring), given ``winner``, the number of the first episode that succeeded (None:
        none yet); always False without a cost budget."""
        budget = self.cost_budget
        if budget is None or self.started < budget or (winner is not None and winner < budget):
            return False
        return judged_by_evaluation or not self._running_below_budget

    def charged(self, winner: int | None) -> int:
        """The run's cost: the episodes numbered below ``winner`` (the number of the episode
        that succeeded), or every episode started when no episode is the winner (a run
        solved by evaluation, or not solved)."""
        return self.started if winner is None else winner
