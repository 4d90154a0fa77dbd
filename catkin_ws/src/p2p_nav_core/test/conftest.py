"""Shared fixtures of the p2p_nav_core unit tests (no ROS master needed)."""
import pathlib

import pytest

REPO = pathlib.Path(__file__).resolve().parents[4]
FIELD_DATA = REPO / 'data' / 'field-data'


@pytest.fixture(scope='session')
def field_data():
    """The copy of the authors' field data shipped in data/field-data."""
    assert FIELD_DATA.is_dir(), f'missing {FIELD_DATA}'
    return FIELD_DATA
