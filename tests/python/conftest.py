import signal

import pytest

import nhtrack


@pytest.fixture(autouse=True)
def ctrl_c_is_a_keyboard_interrupt():
    """Ctrl-C raises KeyboardInterrupt during every test, as in an interactive session, even
    when pytest was started with SIGINT ignored (a background job of a non-interactive shell,
    where `_thread.interrupt_main` does nothing)."""
    before = signal.getsignal(signal.SIGINT)
    if before is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    if before is signal.SIG_IGN:
        signal.signal(signal.SIGINT, before)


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
