"""How fast the tool goes into contact and up, how long a move may take to arrive, and when
Spot counts as standing: one executor for every strategy, so that a time ratio between
strategies measures the strategy and not its settings. The sequential grasp plays these as
timed trajectories, the continuous one as a servo along a moving target; both are judged by the
same arrival rule."""

from __future__ import annotations

DESCEND_SPEED = 0.15  # m/s of the tool along the approach: a gentle contact with the plush
LIFT_SPEED = 0.25  # m/s up, holding the object
ARRIVED = 0.01  # m: the tool reached the end of a move
# rad: every joint within this of a trajectory's end; at the arm's ~1 m reach (FACTS §1) the
# shoulder's 0.01 rad is the tool's 1 cm of ARRIVED.
ARRIVED_JOINTS = 0.01
SETTLE_MAX = 0.3  # s after a move's end, at most, for the tool to get there
STILL_SPEED = 0.03  # m/s: Spot is standing
STILL_TURN = 0.05  # rad/s: nor turning on the spot
