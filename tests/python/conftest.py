import pytest

import nhtrack


@pytest.fixture(scope="session")
def paper_traj():
    """One 10 s run of the paper preset, shared by the tests that only read it."""
    return nhtrack.Simulator.paper().run(t_end=10.0, dt=1e-3, log_every=1)
