import pytest

from flapfoil.models.validation import read_table


def read_shared_csv(name):
    """Rows of a published-data CSV in ../shared/data; the test is skipped where that folder is absent."""
    try:
        return read_table(name)
    except FileNotFoundError as err:
        pytest.skip(str(err))
