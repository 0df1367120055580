"""Body codes: node id = body code × 10⁶ + running index along the body (from 1).

| code        | body                                  |
|-------------|---------------------------------------|
| 11          | ``left_rail`` of a plain line          |
| 12          | ``right_rail`` of a plain line         |
| 1000 + k    | sleeper number k (from 1, in x order) |

Turnout bodies take the codes of the paper's deck (21 straight stock rail, 25 crossing rail, …)
and are listed with the turnout generator.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from turnout.fe.model import NODE_ID_FACTOR  # the numbering the deck reader also relies on

PLAIN_LINE_RAILS = {"left_rail": 11, "right_rail": 12}
SLEEPER_CODE_BASE = 1000


def node_ids(code: int, count: int) -> NDArray[np.int64]:
    """Ids of ``count`` nodes of body ``code``: code × 10⁶ + 1 … count."""
    return code * NODE_ID_FACTOR + np.arange(1, count + 1, dtype=np.int64)


def sleeper_name(number: int) -> str:
    """Body name of sleeper ``number`` (from 1)."""
    return f"sleeper_{number:04d}"
