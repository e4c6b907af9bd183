import os

os.environ.setdefault("MPLBACKEND", "Agg")

import matplotlib  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402

matplotlib.use("Agg")

settings.register_profile("lazyveh", derandomize=True, deadline=None, max_examples=60)
settings.load_profile("lazyveh")


@pytest.fixture
def chapter_car():
    from lazyveh_ctrl import Vehicle

    return Vehicle.from_preset("chapter")


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def random_vehicles(rng, n, spread=0.2, base=None):
    """Seeded random vehicles around the chapter car (+-spread)."""
    from lazyveh_ctrl import Vehicle

    base = base or Vehicle.from_preset("chapter")
    out = []
    for _ in range(n):
        f = 1 + spread * rng.uniform(-1, 1, 6)
        out.append(Vehicle(*(base.params * f)))
    return out


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


@pytest.fixture
def random_cars(rng):
    return lambda n, spread=0.2: random_vehicles(rng, n, spread)
