"""The check of an agent's action at the environments' entry points (dm_env and Gymnasium).

An action reaches MuJoCo only as a finite real array of the action's shape: a NaN, an Inf, a
string or a wrong shape would otherwise surface as a MuJoCo warning (``mjWARN_BADCTRL``) and a
``PhysicsError`` about the physics, not about the action. Values beyond the actuators' limits are
allowed: MuJoCo clamps them to the ctrlrange, as it does for any controller.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from admittance_bench.errors import ActionError


def _shown(value: Any) -> str:
    text = np.array2string(value, threshold=8) if isinstance(value, np.ndarray) else repr(value)
    return " ".join(text.split()).replace("[ ", "[")


def check_action(
    action: Any, shape: tuple[int, ...], name: str = "action", what: str = "torques [N m]"
) -> np.ndarray:
    """``action`` as a new float64 array of ``shape``, or one ``ActionError`` naming ``name``.

    Allowed: a real (integer or floating) array or nested sequence of exactly ``shape``, every
    entry finite. Rejected, before anything is simulated: another shape, a scalar, booleans,
    complex numbers, strings or objects, NaN and Inf. ``what`` says what the entries are.
    """
    try:
        array = np.asarray(action)
        if array.dtype.kind in "iuf" and array.shape == tuple(shape):
            values = array.astype(np.float64)
            if np.isfinite(values).all():  # the common case: a good action, nothing to say
                return values
    except (TypeError, ValueError):  # ragged nested lists
        pass
    allowed = f"{int(np.prod(shape))} finite {what} of shape {tuple(shape)}"
    try:
        array = np.asarray(action)
    except (TypeError, ValueError):  # ragged nested lists
        raise ActionError(
            f"{name}={_shown(action)} is invalid: allowed is {allowed} (a ragged sequence)"
        ) from None
    if array.dtype.kind not in "iuf":
        raise ActionError(
            f"{name}={_shown(action)} is invalid: allowed is {allowed} "
            f"(its dtype is {array.dtype}, not a real number type)"
        )
    if array.shape != tuple(shape):
        raise ActionError(
            f"{name}={_shown(action)} is invalid: allowed is {allowed} (its shape is {array.shape})"
        )
    values = array.astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        i = int(bad[0])
        first = f"{name}[{i}]={float(values.flat[i])}"
        raise ActionError(
            f"{name}={_shown(values)} is invalid: allowed is {allowed} "
            f"({bad.size} of {values.size} entries not finite, first {first})"
        )
    return values
