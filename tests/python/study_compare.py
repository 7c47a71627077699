"""What the studies' tests share (tests/python/test_studies*.py): a study run by the CLI, its
JSON and CSV files read back, two summaries compared field by field apart from the machine's and
the front end's fields, and a SIGINT (Ctrl-C) sent to this process once a study has started."""

import contextlib
import json
import os
import signal
import subprocess
import threading

import numpy as np
import pytest

# Keys of a summary that measure the machine or name the front end, not the study.
MACHINE_KEYS = {"wall_time_s", "trials_per_second", "simulated_seconds_per_wall_second",
                "command_line", "command"}


def run_cli(cli, *args):
    r = subprocess.run([cli, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def read_json(path):
    with open(path) as f:
        return json.load(f)


def csv_table(path):
    """A CSV of the CLI as the module reads its own (numpy.genfromtxt, one named field per
    column)."""
    return np.genfromtxt(path, delimiter=",", names=True, dtype=None, encoding="utf-8", ndmin=1)


def assert_same_summary(expected, actual, path="summary"):
    """Field by field, recursively: the same keys and the same numbers (both files are written
    by the same code from the same doubles), apart from MACHINE_KEYS."""
    if isinstance(expected, dict):
        assert isinstance(actual, dict), path
        assert set(expected) == set(actual), path
        for key in expected:
            if key not in MACHINE_KEYS:
                assert_same_summary(expected[key], actual[key], f"{path}.{key}")
    else:
        assert actual == expected, path


@contextlib.contextmanager
def sigint_once(started):
    """Sends SIGINT to this process when the threading.Event `started` is set (a study's
    progress callback sets it), as Ctrl-C would; the event is set on leaving, so the helper
    thread always ends."""
    def interrupt():
        if started.wait(60):  # a safety timeout, not a measurement
            os.kill(os.getpid(), signal.SIGINT)

    killer = threading.Thread(target=interrupt)
    killer.start()
    try:
        yield
    finally:
        started.set()
        killer.join()


def interrupt_after(study, system, after, **options):
    """Runs study(system, progress=..., **options) and sends SIGINT once its progress callback
    has counted `after` units (trials, values, cells, ...); the call must raise
    KeyboardInterrupt. Returns the last (done, total) the study reported."""
    started = threading.Event()
    last = []

    def progress(done, total):
        last[:] = [(done, total)]
        if done >= after:
            started.set()

    with sigint_once(started), pytest.raises(KeyboardInterrupt):
        study(system, progress=progress, **options)
    return last[0]
