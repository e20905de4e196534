"""Goal-condition timers with the reference engine's bookkeeping.

A tracker is told when a solid enters or leaves a goal region (sensor begin / separate) or when
two solids start or stop touching, and keeps the clock time at which the current success streak
began. The puzzle is won at a clock step once ``duration - (time - t_in)`` is no longer positive,
computed in the float-accumulated clock exactly as the reference does.

A tracker knows nothing of the simulation: it reads the clock through a ``clock()`` callable
and asks ``centre_inside(solid, region)`` whether a solid's centre lies in a region.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from puzzles.spec import ANY, InGoal, Touch

NOT_IN = -1.0

Clock = Callable[[], float]
RegionTest = Callable[[str, str], bool]


def _won(duration: float, time: float, t_in: float) -> bool:
    return t_in != NOT_IN and max(duration - (time - t_in), 0) == 0


class GoalTracker(Protocol):
    needs_contacts: bool
    polled: bool

    def poll(self) -> None: ...

    def region_enter(self, solid: str, region: str) -> None: ...

    def region_leave(self, solid: str, region: str) -> None: ...

    def contact_begin(self, a: str, b: str) -> None: ...

    def contact_end(self, a: str, b: str) -> None: ...

    def time_in(self) -> float: ...

    def won(self, time: float) -> bool: ...


class _Base:
    needs_contacts = False
    polled = False  # whether the simulation calls poll() after every clock step

    def poll(self) -> None:
        pass

    def __init__(self, duration: float, clock: Clock, centre_inside: RegionTest):
        self.duration = duration
        self.clock = clock
        self._centre_inside = centre_inside
        self.t_in = NOT_IN

    def region_enter(self, solid: str, region: str) -> None:
        pass

    def region_leave(self, solid: str, region: str) -> None:
        pass

    def contact_begin(self, a: str, b: str) -> None:
        pass

    def contact_end(self, a: str, b: str) -> None:
        pass

    def time_in(self) -> float:
        return self.t_in

    def won(self, time: float) -> bool:
        return _won(self.duration, time, self.time_in())


class SpecificInGoal(_Base):
    """One target: restart at each entry; stop when its centre has left the region."""

    def __init__(self, goal: str, target: str, duration: float, clock: Clock,
                 centre_inside: RegionTest):
        super().__init__(duration, clock, centre_inside)
        self.goal, self.target = goal, target

    def region_enter(self, solid: str, region: str) -> None:
        if region == self.goal and solid == self.target:
            self.t_in = self.clock()

    def region_leave(self, solid: str, region: str) -> None:
        if region == self.goal and solid == self.target and not self._centre_inside(solid, region):
            self.t_in = NOT_IN


class ManyInGoal(_Base):
    """Several targets: start at the first entry; stop when the last one inside leaves."""

    def __init__(self, goal: str, targets: list[str], duration: float, clock: Clock,
                 centre_inside: RegionTest):
        super().__init__(duration, clock, centre_inside)
        self.goal, self.targets = goal, set(targets)
        self.inside: list[str] = []

    def region_enter(self, solid: str, region: str) -> None:
        if region == self.goal and solid in self.targets and solid not in self.inside:
            self.inside.append(solid)
            if len(self.inside) == 1:
                self.t_in = self.clock()

    def region_leave(self, solid: str, region: str) -> None:
        if region == self.goal and solid in self.inside:
            self.inside.remove(solid)
            if not self.inside:
                self.t_in = NOT_IN


class AnyInGoal(_Base):
    """Any solid but the excluded ones; each keeps its own entry time."""

    def __init__(self, goal: str, exclude: list[str], duration: float, clock: Clock,
                 centre_inside: RegionTest):
        super().__init__(duration, clock, centre_inside)
        self.goal, self.exclude = goal, set(exclude)
        self.entered: dict[str, float] = {}

    def region_enter(self, solid: str, region: str) -> None:
        if region == self.goal and solid not in self.entered and solid not in self.exclude:
            self.entered[solid] = self.clock()

    def region_leave(self, solid: str, region: str) -> None:
        if region == self.goal and solid in self.entered and not self._centre_inside(solid, region):
            del self.entered[solid]

    def time_in(self) -> float:
        if not self.entered:
            return NOT_IN
        return min(min(self.entered.values()), self.clock())


class Touching(_Base):
    """Two named solids (or one and any other, with ``"*"``) in contact."""

    needs_contacts = True

    def __init__(self, a: str, b: str, duration: float, clock: Clock,
                 centre_inside: RegionTest):
        super().__init__(duration, clock, centre_inside)
        self.a, self.b = a, b

    def _matches(self, x: str, y: str) -> bool:
        if self.b == ANY:
            return self.a in (x, y)
        return {x, y} == {self.a, self.b}

    def contact_begin(self, a: str, b: str) -> None:
        if self._matches(a, b):
            self.t_in = self.clock()

    def contact_end(self, a: str, b: str) -> None:
        if self._matches(a, b):
            self.t_in = NOT_IN


class PolledTouching(Touching):
    """PHYRE's touching: polled after every clock step, won after enough touching steps.

    Contacts are counted per pair of shapes (a compound body touches through any of its
    shapes); ``gap()`` gives the gap between the two objects when both are balls (else None).
    ``streak`` is the current run of touching clock steps, ``longest`` the longest so far.
    """

    polled = True

    def __init__(self, a: str, b: str, duration: float, clock: Clock,
                 centre_inside: RegionTest, steps: int, tolerance: float,
                 gap: Callable[[], float | None]):
        super().__init__(a, b, duration, clock, centre_inside)
        self.steps, self.tolerance, self.gap = steps, tolerance, gap
        self.contacts = 0
        self.streak = 0
        self.longest = 0

    def contact_begin(self, a: str, b: str) -> None:
        if self._matches(a, b):
            self.contacts += 1

    def contact_end(self, a: str, b: str) -> None:
        if self._matches(a, b):
            self.contacts = max(self.contacts - 1, 0)

    def poll(self) -> None:
        r"""Read the state after a clock step: extend or break the streak."""
        gap = self.gap() if self.contacts == 0 else None
        if self.contacts > 0 or (gap is not None and gap < self.tolerance):
            self.streak += 1
            if self.streak == 1:
                self.t_in = self.clock()
            if self.streak > self.longest:
                self.longest = self.streak
        else:
            self.streak, self.t_in = 0, NOT_IN

    def won(self, time: float) -> bool:
        return self.streak >= self.steps


def make_tracker(goal: InGoal | Touch, clock: Clock, centre_inside: RegionTest,
                 clock_step: float = 1.0,
                 ball_gap: Callable[[str, str], Callable[[], float] | None] | None = None
                 ) -> GoalTracker:
    r"""The tracker for a goal condition.

    Args:
        goal: the spec's goal condition.
        clock: the current clock time (s), read when a streak starts.
        centre_inside: ``centre_inside(solid, region)``, whether the solid's centre lies
            strictly inside the region.
        clock_step: the clock step (s), for a polled touch goal's number of steps.
        ball_gap: ``ball_gap(a, b)``, a function giving the gap between two single-ball
            objects (None for other pairs), for a touch goal with a tolerance.
    """
    args = (goal.duration, clock, centre_inside)
    if isinstance(goal, Touch) and goal.tolerance is not None:
        a, b = goal.objects
        steps = max(round(goal.duration / clock_step), 1)
        gap = (ball_gap(a, b) if ball_gap is not None and b != ANY else None) or (lambda: None)
        return PolledTouching(a, b, *args, steps=steps, tolerance=goal.tolerance, gap=gap)
    if isinstance(goal, Touch):
        return Touching(goal.objects[0], goal.objects[1], *args)
    if goal.any_object:
        return AnyInGoal(goal.goal, goal.exclude, *args)
    if len(goal.objects) == 1:
        return SpecificInGoal(goal.goal, goal.objects[0], *args)
    return ManyInGoal(goal.goal, goal.objects, *args)
