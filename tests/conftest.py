import pytest

from puzzles.families.vt.library import reference_dir


@pytest.fixture(scope="session")
def reference():
    """``shared/reference`` beside the project; tests that need it skip cleanly without it."""
    ref = reference_dir()
    if ref is None:
        pytest.skip("reference data (../shared/reference) not available")
    return ref
