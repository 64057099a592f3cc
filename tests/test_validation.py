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


def test_output_paths_below_a_plain_file_are_refused_before_any_work(tmp_path):
    from lfd.validation import check_out_file, check_out_folder

    (tmp_path / "plain").write_text("x")
    with pytest.raises(InvalidInputError, match="is a file, not a folder"):
        check_out_file(tmp_path / "plain" / "deeper" / "x.png", (".png",))
    with pytest.raises(InvalidInputError, match="is a file, not a folder"):
        check_out_folder(tmp_path / "plain" / "run")
    assert check_out_folder(tmp_path / "new" / "run") == tmp_path / "new" / "run"  # not made yet: fine
