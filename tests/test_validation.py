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


@pytest.mark.parametrize(("value", "kwargs", "message"), [
    (0, {"minimum": 1, "integer": True}, r"^--n: expected an integer >= 1, got 0$"),
    (2.5, {"minimum": 1, "integer": True}, r"^--n: expected an integer >= 1, got 2\.5$"),
    (float("nan"), {"minimum": 0, "unit": "m"}, r"^--n: expected a finite number >= 0 \[m\], got nan$"),
    (float("inf"), {}, r"^--n: expected a finite number, got inf$"),
    (0.0, {"minimum": 0, "min_open": True}, r"^--n: expected a finite number > 0, got 0\.0$"),
    (1.0, {"minimum": 0, "maximum": 1, "min_open": True, "max_open": True},
     r"^--n: expected a finite number in \(0, 1\), got 1\.0$"),
    (256, {"minimum": 0, "maximum": 255}, r"^--n: expected a finite number in \[0, 255\], got 256$"),
    ("abc", {}, r"^--n: expected a finite number, got 'abc'$"),
])
def test_check_number_names_the_value_and_the_expected_range(value, kwargs, message):
    from lfd.validation import check_number

    with pytest.raises(InvalidInputError, match=message):
        check_number(value, "--n", **kwargs)


def test_check_number_returns_a_valid_value_unchanged():
    from lfd.validation import check_number, check_seed

    assert check_number(3, "--n", minimum=1, integer=True) == 3
    assert check_number(0.0, "--x", minimum=0) == 0.0  # a closed bound admits the bound itself
    assert check_number(1.0, "--x", minimum=0, maximum=1) == 1.0
    assert check_seed(0) == 0
    with pytest.raises(InvalidInputError, match=r"--seed: expected an integer >= 0, got -1"):
        check_seed(-1)


def test_check_array_names_how_many_values_are_not_finite_and_where():
    import numpy as np

    from lfd.validation import check_array

    a = np.zeros((5, 3))
    a[2, 1], a[4, 0] = np.nan, np.inf
    with pytest.raises(InvalidInputError, match=r"^pos: contains NaN or infinite values \(2 of 15, first nan at "
                       r"index \(2, 1\)\); expected finite numbers$"):
        check_array(a, "pos", (None, 3))
    with pytest.raises(InvalidInputError, match=r"^pos: expected shape \(\*, 2\), got \(5, 3\)$"):
        check_array(a, "pos", (None, 2))
    with pytest.raises(InvalidInputError, match=r"^v: expected shape \(3,\), got \(2,\)$"):
        check_array([1.0, 2.0], "v", (3,))
    assert check_array(np.ones((4, 2)), "pos", (None, 2)).dtype == np.float64
