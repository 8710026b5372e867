import pytest

import nhtrack


@pytest.fixture(scope="session")
def paper_traj():
    """One 10 s run of the paper preset, shared by the tests that only read it."""
    return nhtrack.Simulator.paper().run(t_end=10.0, dt=1e-3, log_every=1)


def interrupted_after(delay, call):
    """Run ``call()`` with a Ctrl-C (KeyboardInterrupt) sent to this thread after ``delay``
    seconds; returns how long it took to stop. Fails if the call ends without being interrupted."""
    import _thread
    import threading
    import time

    timer = threading.Timer(delay, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        timer.cancel()
    return time.perf_counter() - start
