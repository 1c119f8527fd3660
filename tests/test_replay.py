"""``stvtol-sim replay``: a recorded run's measurements into observer nodes (issue 19, part 1).

One short composed SCFO run of ``paper_observers`` (1 s of sim time) is recorded once for the
module; the tests replay it (or copies of its bag with topics left out) through real observer
nodes over DDS.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from graph_helpers import payloads
from rosbags.rosbag2 import Reader

from stvtol_bringup.bag_writer import BagWriter
from stvtol_bringup.replay import ReplayError, plan_observers
from stvtol_bringup.replay_report import reproduction
from stvtol_bringup.sim_cli import main

pytestmark = pytest.mark.ros

OBSERVER_TOPICS = ("state", "disturbance", "status")


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Run directory (bag/, params/) of a 1 s lockstep SCFO/ESMC run, composed."""
    run_dir = tmp_path_factory.mktemp("run") / "scfo_run"
    status = main(["run", "paper_observers", "--composed", "--duration", "1", "--seed", "2",
                   "--out", str(run_dir)])
    assert status == 0
    return run_dir


def copy_bag(source: Path, target: Path, drop: tuple[str, ...] = (), pad: str = "") -> Path:
    """A copy of bag ``source`` (raw, same log times and run info) without the topics that
    start with any of ``drop``; the payloads of topic ``pad`` get two trailing zero bytes (the
    alignment padding of a sample that crossed processes)."""
    metadata = yaml.safe_load((source / "metadata.yaml").read_text())
    custom = metadata["rosbag2_bagfile_information"].get("custom_data") or {}
    with Reader(source) as reader, BagWriter(target) as writer:
        for key, value in custom.items():
            writer.set_custom_data(key, value)
        kept = [c for c in reader.connections if not c.topic.startswith(drop)]
        channels = {c.id: writer.add_topic(c.topic, c.msgtype) for c in kept}
        for connection, timestamp, raw in reader.messages(connections=kept):
            extra = b"\0\0" if connection.topic == pad else b""
            writer.write(channels[connection.id], timestamp, bytes(raw) + extra)
    return target


def test_replay_reproduces_the_recorded_scfo_byte_for_byte(recorded_run, tmp_path, capsys):
    out = tmp_path / "replay"
    assert main(["replay", str(recorded_run), "--observer", "scfo", "leso", "--out",
                 str(out)]) == 0
    printed = capsys.readouterr().out
    assert "scfo: the run's own observer reproduced exactly" in printed
    original = payloads(recorded_run / "bag")
    replayed = payloads(out / "bag")
    for name in OBSERVER_TOPICS:
        recorded = original[f"/stvtol/observer/{name}"]
        assert replayed[f"/replay/scfo/observer/{name}"] == recorded, name
    assert len(replayed["/replay/scfo/observer/state"]) == 200  # every tick, once
    assert replayed["/replay/leso/observer/disturbance"] != original[
        "/stvtol/observer/disturbance"]
    # Each node's parameters as started; the SCFO's are the run's own but for the readers.
    run_params = yaml.safe_load((recorded_run / "params/observer.yaml").read_text())
    scfo = yaml.safe_load((out / "params/observer_scfo.yaml").read_text())
    own = run_params["observer"]["ros__parameters"]
    started = scfo["observer_scfo"]["ros__parameters"]
    assert {k: v for k, v in started.items() if k != "expected_readers"} == {
        k: v for k, v in own.items() if k != "expected_readers"}
    leso = yaml.safe_load((out / "params/observer_leso.yaml").read_text())
    assert leso["observer_leso"]["ros__parameters"]["kind"] == "leso"
    # The report scores every observer against the ground truth and against each other.
    metrics = yaml.safe_load((out / "metrics.yaml").read_text())
    assert set(metrics["reproduction"]) == {"scfo"}
    assert metrics["ground_truth"]["scfo"] == metrics["ground_truth"]["recorded (scfo)"]
    assert metrics["ground_truth"]["leso"]["est_d_q"] > 0
    assert metrics["innovation"]["leso"]["theta"]["n"] > 150
    assert "scfo vs leso" in metrics["disturbance"]["pairs"]
    report = (out / "report.md").read_text()
    assert "reproduced exactly (byte-identical CDR)" in report
    assert "## Against the ground truth" in report and "| leso |" in report
    assert not list(tmp_path.glob(".replay.partial-*"))
    # A run recorded one process per node carries DDS alignment padding: matched on content.
    padded = copy_bag(recorded_run / "bag", tmp_path / "padded", pad="/stvtol/observer/status")
    (observer,) = plan_observers(own, ["scfo"], None)
    check = reproduction(padded, out / "bag", observer, 5_000_000)
    assert check["status"]["identical"] == 0
    assert check["status"]["same_content"] == check["status"]["recorded"] > 0
    assert check["status"]["first_difference_tick"] is None
    assert check["state"]["identical"] == 200


def test_replay_of_a_bag_without_ground_truth_compares_the_observers(recorded_run, tmp_path):
    # A real flight has no ground truth (and no params/ beside the bag: the run info is used).
    flight = copy_bag(recorded_run / "bag", tmp_path / "flight" / "bag",
                      drop=("/stvtol/ground_truth",))
    assert main(["replay", str(flight), "--observer", "lesof", "--omega-o", "15"]) == 0
    out = tmp_path / "flight" / "replay"
    metrics = yaml.safe_load((out / "metrics.yaml").read_text())
    assert metrics["ground_truth"] is None
    assert metrics["reproduction"] == {}  # ω_o 15 is not the run's observer
    assert metrics["observers"] == {"lesof_w15": {"kind": "lesof", "omega_o": 15.0}}
    assert set(metrics["innovation"]) == {"lesof_w15", "recorded (scfo)"}
    assert "lesof_w15 vs recorded (scfo)" in metrics["disturbance"]["pairs"]
    assert "no `/stvtol/ground_truth/*`" in (out / "report.md").read_text()
    info = yaml.safe_load((out / "replay.yaml").read_text())
    assert info["source_parameters"].endswith("(run info)")


def test_a_bag_without_the_needed_topics_is_refused_naming_them(recorded_run, tmp_path,
                                                                capsys):
    bag = copy_bag(recorded_run / "bag", tmp_path / "partial" / "bag",
                   drop=("/stvtol/odom", "/clock"))
    assert main(["replay", str(bag)]) == 1
    error = capsys.readouterr().err
    assert error.startswith("error: ") and "Traceback" not in error
    assert "missing topic(s) /stvtol/odom, /clock" in error
    assert sorted(p.name for p in (tmp_path / "partial").iterdir()) == ["bag"]


@pytest.mark.parametrize(("arguments", "message"), [
    (["--observer", "scfo", "leso", "--omega-o", "20", "30", "40"],
     "--omega-o takes one value or one per observer"),
    (["--omega-o", "500"], "refused its parameters"),  # the discrete SCFO would be unstable
    (["--observer", "leso", "leso"], "observer 'leso' requested twice"),
])
def test_bad_replay_requests_are_refused_and_write_nothing(recorded_run, tmp_path, capsys,
                                                           arguments, message):
    out = tmp_path / "out"
    assert main(["replay", str(recorded_run / "bag"), "--out", str(out), *arguments]) == 1
    error = capsys.readouterr().err
    assert error.startswith("error: ") and message in error and "Traceback" not in error
    assert list(tmp_path.iterdir()) == []


def test_replay_refuses_missing_bags_and_foreign_output_directories(recorded_run, tmp_path,
                                                                   capsys):
    assert main(["replay", str(tmp_path / "nothing")]) == 1
    assert "no such bag directory" in capsys.readouterr().err
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("keep")
    assert main(["replay", str(recorded_run), "--out", str(foreign)]) == 1
    assert "is not an earlier replay" in capsys.readouterr().err
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]


def test_observer_labels_and_omegas():
    source = {"kind": "scfo", "odom_latency_ticks": 1}
    plain = plan_observers(source, ["scfo", "leso"], None)
    assert [o.label for o in plain] == ["scfo", "leso"]
    assert "omega_o" not in plain[0].parameters
    assert plain[1].parameters["expected_readers"] == [
        "/replay/leso/observer/state:1", "/replay/leso/observer/disturbance:1",
        "/replay/leso/observer/status:1"]
    paired = plan_observers(source, ["scfo", "scfo"], [20.0, 32.5])
    assert [o.label for o in paired] == ["scfo_w20", "scfo_w32p5"]
    assert paired[1].parameters["omega_o"] == 32.5
    with pytest.raises(ReplayError, match="requested twice"):
        plan_observers(source, ["scfo", "scfo"], [20.0])
