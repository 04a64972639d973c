"""The libmien under test, for both oracles: MIEN_LIBRARY names it (ctest sets it)."""
import os

import pytest

import oracle


@pytest.fixture(scope="module")
def engine():
    library = os.environ.get("MIEN_LIBRARY")
    assert library, "MIEN_LIBRARY names the libmien to test"
    return oracle.load_engine(library)
