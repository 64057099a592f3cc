"""Crash safety: the kill campaign in short (2 kills of ``collect demos``), and the full one (slow)."""

import importlib.util
import sys
from pathlib import Path

import pytest

_SCRIPT = Path(__file__).resolve().parents[1] / "experiments" / "kill_campaign.py"


def _campaign():
    spec = importlib.util.spec_from_file_location("kill_campaign", _SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["kill_campaign"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_two_kills_of_collect_demos_lose_nothing(tmp_path):
    import json

    kc = _campaign()
    assert kc.main(["--kills", "2", "--commands", "demos", "--out", str(tmp_path), "--seed", "3"]) == 0
    (r,) = json.loads((tmp_path / "results.json").read_text())["results"]
    assert r["kills"] == 2 and r["unreadable"] == 0 and r["finished_units_lost_max"] == 0
    assert r["duplicates"] == 0 and r["final_equal"] and r["units"] == 3


@pytest.mark.slow
def test_full_kill_campaign(tmp_path):
    kc = _campaign()
    # collect demos is killed in the default suite above; the README table is --kills 20 (tens of minutes)
    assert kc.main(["--kills", "1", "--commands", "pushes,images,seds", "--out", str(tmp_path)]) == 0
