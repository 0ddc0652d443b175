"""CI cannot pass or fail by chance: property tests are derandomised unless a search is asked for."""

import os

from hypothesis import settings


def test_property_tests_are_derandomised_unless_a_search_is_asked_for():
    # The "ci" profile of tests/conftest.py is the default; FCTL_HYPOTHESIS=search draws anew.
    wanted = os.environ.get("FCTL_HYPOTHESIS", "ci") == "ci"
    assert settings.default.derandomize is wanted
