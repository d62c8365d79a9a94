"""Argument checks shared by every env and agent: each error says what was wrong and what is valid."""

from __future__ import annotations

import operator
from math import isfinite

import numpy as np

from ._core import InvalidActionError

OBS_SHAPE = (96, 96, 3)
ACTION_LOW = np.array([-1.0, 0.0, 0.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0, 1.0], dtype=np.float32)
MAX_AGENTS = 64
_VALID_ACTION = (
    "an action is 3 finite numbers (steer in [-1, 1], gas in [0, 1], brake in [0, 1]), "
    "e.g. np.array([0.0, 1.0, 0.0], np.float32)"
)


def exclusive(method, *args, **kwargs):
    """Calls a core env method, saying so plainly when another thread is inside the same env.

    The core releases the GIL while it steps; a second thread's call meanwhile finds the env
    borrowed, which pyo3 reports as "Already borrowed"."""
    try:
        return method(*args, **kwargs)
    except RuntimeError as e:
        if "lready borrowed" in str(e) or "lready mutably borrowed" in str(e):
            raise RuntimeError(
                "this env is in use by another thread: an env is not thread-safe; "
                "give each thread its own env (or use VectorEnv, which steps many envs on Rust threads)"
            ) from None
        raise


def check_action(action, who: str) -> list:
    """`action` as a list of 3 finite numbers, or InvalidActionError.

    The fast path (an ndarray of shape (3,) with a real dtype, what action spaces sample) avoids
    numpy's per-call overhead: these checks run for every car at every step."""
    if type(action) is np.ndarray and action.shape == (3,) and action.dtype.kind in "fiu":
        v = action.tolist()
    else:
        try:
            arr = np.asarray(action)
        except Exception as e:  # noqa: BLE001 - anything numpy cannot read is a bad action
            raise InvalidActionError(f"action for {who} is not an array ({e}); {_VALID_ACTION}") from None
        if arr.dtype.kind not in "fiu":
            raise InvalidActionError(
                f"action for {who} has dtype {arr.dtype}; it must hold real numbers "
                f"(float32 as the action space, or any float or int dtype); {_VALID_ACTION}"
            )
        if arr.shape != (3,):
            raise InvalidActionError(f"action for {who} has shape {arr.shape}, expected (3,); {_VALID_ACTION}")
        v = arr.astype(np.float64).tolist()
    if not (isfinite(v[0]) and isfinite(v[1]) and isfinite(v[2])):
        raise InvalidActionError(f"action for {who} is {v}: NaN or infinity; {_VALID_ACTION}")
    return v


def check_batch_actions(actions, shape: tuple) -> np.ndarray:
    """A batch of actions as a C-contiguous little-endian float64 array of `shape`, or
    InvalidActionError (the Rust side rejects NaN and infinity, naming the env and car)."""
    if type(actions) is np.ndarray:
        arr = actions
    else:
        try:
            arr = np.asarray(actions)
        except Exception as e:  # noqa: BLE001
            raise InvalidActionError(f"actions are not an array ({e}); expected shape {shape}") from None
    if arr.dtype.kind not in "fiu":
        raise InvalidActionError(
            f"actions have dtype {arr.dtype}; they must be real numbers (float32 as the action space)"
        )
    if arr.shape != shape:
        raise InvalidActionError(
            f"actions have shape {arr.shape}, expected {shape} (num_envs, num_agents, 3: steer, gas, brake)"
        )
    return np.ascontiguousarray(arr, dtype="<f8")


def check_int(value, name: str, lo: int, hi: int, hint: str = "") -> int:
    """An int in [lo, hi] (numpy ints accepted, bools and floats not), or ValueError."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be an int in [{lo}, {hi}]{hint}, got {value!r}")
    try:
        v = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be an int in [{lo}, {hi}]{hint}, got {value!r}") from None
    if not lo <= v <= hi:
        raise ValueError(f"{name} must be an int in [{lo}, {hi}]{hint}, got {v}")
    return v


def check_seed(seed, name: str = "seed"):
    """None or an int in [0, 2**64)."""
    if seed is None:
        return None
    return check_int(seed, name, 0, 2**64 - 1, " or None")


def check_choice(value, name: str, valid: tuple):
    if value not in valid:
        shown = ", ".join(repr(v) for v in valid)
        raise ValueError(f"{name} must be one of {shown}; got {value!r}")
    return value


def check_observation(obs, name: str = "observation") -> bytes:
    """A (96, 96, 3) uint8 image as bytes, or ValueError."""
    arr = np.asarray(obs)
    if arr.shape != OBS_SHAPE or arr.dtype != np.uint8:
        raise ValueError(
            f"{name} must be a (96, 96, 3) uint8 array (an env observation), got shape {arr.shape} dtype {arr.dtype}"
        )
    return np.ascontiguousarray(arr).tobytes()
