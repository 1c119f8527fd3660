"""Topic matching and remapping rules of the recorder/player (pure functions)."""

import pytest

from stvtol_bringup.contract import normalise_topic, parse_remappings, under_prefix, wanted


def test_prefix_matches_whole_segments_only():
    assert under_prefix("/stvtol/imu", "/stvtol")
    assert under_prefix("/stvtol/imu", "/stvtol/")
    assert under_prefix("/stvtol", "/stvtol")
    assert not under_prefix("/stvtolx/imu", "/stvtol")
    assert not under_prefix("/wind", "/wind/dryden")
    assert under_prefix("/anything/at/all", "/")


def test_wanted_combines_list_and_prefixes():
    assert wanted("/a/b", ["/a/b"], [])
    assert wanted("/c/d", [], ["/c"])
    assert not wanted("/e", ["/a/b"], ["/c"])


def test_normalise_and_remappings():
    assert normalise_topic("stvtol/odom/") == "/stvtol/odom"
    assert parse_remappings(["/a:=/b", "c:=d/"]) == {"/a": "/b", "/c": "/d"}
    with pytest.raises(ValueError, match="'/a=/b'"):
        parse_remappings(["/a=/b"])
    with pytest.raises(ValueError, match="form"):
        parse_remappings([":=/b"])
