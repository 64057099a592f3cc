"""The shared validators: a valid value passes through unchanged; a bad one raises naming every choice."""

import pytest

from lfd.errors import InvalidInputError
from lfd.validation import check_choice


def test_check_choice_returns_a_valid_value():
    assert check_choice("height", ("height", "given"), "strategy") == "height"


def test_check_choice_names_the_value_and_every_choice():
    with pytest.raises(InvalidInputError, match=r"unknown strategy 'tallest'\. Available strategies: \['height', "
                       r"'given'\]"):
        check_choice("tallest", ("height", "given"), "strategy", plural="strategies")
    with pytest.raises(InvalidInputError, match="Available cells"):
        check_choice("kitchen", iter(["katana", "ur10"]), "cell")  # any iterable of choices
