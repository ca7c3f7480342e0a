"""Shared by the energy-closure tests: the steps away from the hammer's contact events."""

import numpy as np

HAMMER_CONTACTS = ("contact_ram_anvil", "contact_casing_anvil", "contact_anvil_follower")


def away_from_hammer_events(result, prefix: str = "hammer") -> tuple[np.ndarray, int]:
    """(mask over the increments ``np.diff`` of a recorded series: True where no hammer
    spring opened or closed within two points, number of events).  The hammer's staggered
    energy at a point uses the forces at it and at the point before, so an event touches
    the increments on either side of it."""
    flags = np.array([result[f"{prefix}.{k}"] for k in HAMMER_CONTACTS]).T
    changed = np.nonzero(np.any(flags[1:] != flags[:-1], axis=1))[0]
    near = np.zeros(len(flags) - 1, bool)
    for j in changed:
        near[max(0, j - 2): j + 3] = True
    return ~near, len(changed)
