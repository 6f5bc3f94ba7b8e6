"""Ctrl-C: SIGINT during a long call raises KeyboardInterrupt within a second; the long calls
release the GIL, so that other Python threads run meanwhile."""

import os
import signal
import threading
import time

import pytest

import formpursuit as fp


def interrupt_after(seconds):
    sent = {}

    def fire():
        sent["at"] = time.monotonic()
        os.kill(os.getpid(), signal.SIGINT)
    timer = threading.Timer(seconds, fire)
    timer.start()
    return timer, sent


# Each call runs for many seconds uninterrupted on any machine (measured on this 2-core box:
# montecarlo ~45 s, simulate ~14 s, sweep ~60 s), far beyond the 0.5 s timer, so "DID NOT RAISE"
# can only mean the interrupt was lost. A 200-point sweep once took 0.39 s: the sweep then finished
# before the signal (CI failure of session 9), hence 20,000 points.
@pytest.mark.parametrize("call", [
    lambda: fp.montecarlo(None, 2_000_000, w_dist="uniform:-2:5", threads=2),
    lambda: fp.simulate(None, t_end=100000.0, dt=1.0, method="bdf"),
    lambda: fp.sweep(None, "w", -1, 1, 20_000, simulate=True),
], ids=["montecarlo", "simulate", "sweep"])
def test_sigint_raises_keyboard_interrupt_within_a_second(call):
    timer, sent = interrupt_after(0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
        latency = time.monotonic() - sent["at"]
    finally:
        timer.cancel()
    assert latency < 1.0, f"KeyboardInterrupt {latency:.2f} s after SIGINT"
    # Python's handler is back: the next call is not cancelled
    assert fp.montecarlo(None, 10).summary["samples"] == 10


def test_interrupted_montecarlo_leaves_complete_rows(tmp_path):
    out = tmp_path / "mc.csv"
    timer, sent = interrupt_after(0.5)
    try:
        with pytest.raises(KeyboardInterrupt):
            fp.montecarlo(None, 2_000_000, w_dist="uniform:-2:5", threads=2, out=out)
    finally:
        timer.cancel()
    lines = out.read_text().splitlines()
    assert lines[0].startswith("sample,") and len(lines) > 1
    rows = len(lines) - 1
    assert lines[-1].startswith(f"{rows - 1},")  # gap-free prefix of complete rows


def test_calls_release_the_gil():
    ticks = []
    done = threading.Event()

    def count():
        while not done.is_set():
            ticks.append(1)
            time.sleep(0.001)
    t = threading.Thread(target=count)
    t.start()
    try:
        start = len(ticks)
        fp.montecarlo(None, 5_000, w_dist="uniform:-2:5", threads=1)
    finally:
        done.set()
        t.join()
    assert len(ticks) - start > 10


def test_a_worker_thread_may_call_the_library():
    result = {}
    t = threading.Thread(target=lambda: result.update(r=fp.simulate(None, t_end=1)))
    t.start()
    t.join()
    assert result["r"].summary["outputs"] == 21
