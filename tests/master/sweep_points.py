"""Point functions of tests/master/test_sweep.py, in a module of their own so that a spawned
worker imports only this (not the test module and the physics it imports)."""
import os
import time

import numpy as np


def toy(point):
    """a * b and a label; ValueError at a = 2, b = 20."""
    time.sleep(0.02)
    if point["a"] == 2.0 and point["b"] == 20.0:
        raise ValueError("no value at a = 2, b = 20")
    return {"y": point["a"] * point["b"], "label": f"a{point['a']:g}"}


def interrupted(point):
    """Ctrl-C during the third point."""
    if point["a"] == 2.0 and point["b"] == 10.0:
        raise KeyboardInterrupt
    return {"y": point["a"] * point["b"]}


def crash(point):
    """The worker process dies at a = 2."""
    if point["a"] == 2.0:
        os._exit(3)
    return {"y": point["a"]}


def bad_result(point):
    """y = 1 at a = 1; an array at a = 2; another name at a = 3."""
    return {"y": np.zeros(2)} if point["a"] == 2.0 else {"y": 1.0} if point["a"] == 1.0 else {"z": 1.0}
