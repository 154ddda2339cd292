"""When the node publishes diagnostics and logs its state: a fixed rate, changes at once.

Pure Python (no ROS import). The node's state is summarised by a *key*, a tuple of short
kinds without numbers (``"stale input"``, not ``"stale input: none for 0.52 s"``), so a
condition whose text changes every tick (an age) is one state. :class:`StatusReporter`
then says, at each control tick or input event,

* **publish**: every ``period_s`` (the ``diagnostics_period_s`` parameter, 1 s), and at
  once when the key changes; changes closer than ``min_interval_s`` (0.1 s) to the
  previous publication wait until that interval has passed (a flapping input cannot
  flood ``/diagnostics``);
* **log**: once per change of key; a key logged less than ``repeat_s`` (5 s) ago is not
  logged again (a condition that comes and goes is logged every 5 s at most).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


def kind(text: str) -> str:
    """A status text up to its first colon: ``"stale scan: 0.6 s old"`` → ``"stale scan"``."""
    return text.split(":", 1)[0].strip()


@dataclass
class StatusReporter:
    """Decides when to publish diagnostics and when to log a state change.

    Parameters
    ----------
    period_s : float
        Time between diagnostics messages, s.
    min_interval_s : float, default=0.1
        Least time between two publications, s (also for changes).
    repeat_s : float, default=5.0
        A state logged this recently is not logged again, s.
    """

    period_s: float
    min_interval_s: float = 0.1
    repeat_s: float = 5.0
    key: tuple | None = None
    _published: float = -math.inf
    _pending: bool = False
    _logged: dict = field(default_factory=dict)

    def update(self, key: tuple, now: float) -> tuple[bool, bool]:
        """``(publish, log)`` for the state ``key`` at time ``now`` (s)."""
        changed = key != self.key
        self.key = key
        log = False
        if changed:
            self._pending = True
            log = now - self._logged.get(key, -math.inf) >= self.repeat_s
            if log:
                self._logged[key] = now
        since = now - self._published
        publish = (self._pending and since >= self.min_interval_s) or since >= self.period_s
        if publish:
            self._published, self._pending = now, False
        return publish, log
