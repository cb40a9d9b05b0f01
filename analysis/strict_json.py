# SPDX-License-Identifier: GPL-2.0-or-later
"""Values for strict JSON: an undefined number (NaN, e.g. a fraction of nothing, or an infinity)
becomes null, which every JSON reader parses; Python's NaN extension is not JSON."""
from __future__ import annotations

import math

import numpy as np


def num(x):
    """JSON-safe number: NaN and infinities become None."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def clean(x):
    """Nested dicts/lists with NaN and infinities as None."""
    if isinstance(x, dict):
        return {k: clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [clean(v) for v in x]
    if isinstance(x, (float, np.floating)):
        return num(x)
    return x
