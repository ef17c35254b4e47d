import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from railviz import fit_track, presets  # noqa: E402


@pytest.fixture(scope="session")
def aln688():
    return presets.vehicle("ALn688")


@pytest.fixture(scope="session")
def alcamo():
    return presets.track("alcamo-marsala")


@pytest.fixture(scope="session")
def short_track():
    """A 24 m section of the Alcamo-Marsala track with fewer modes: fast runs for C62A."""
    return presets.track("alcamo-marsala").replace(length=24.05, mode_count=74)


@pytest.fixture(scope="session")
def short_section(short_track):
    """The 24 m section lengthened by whole bays for the C62A (38.35 m, 118 modes): the
    shortest on which its every wheel passes mid-track inside the measuring window, so that a
    run with the default layout takes it as it is (a length you set is not lengthened)."""
    return fit_track(short_track, presets.vehicle("C62A"))
