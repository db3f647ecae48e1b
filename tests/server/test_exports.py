"""Exports of a Study 1 run with simulated trials: tables, trajectories, MCAP, bundle, publishable mode, audit."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
import zipfile
from datetime import timezone

import numpy as np
import pyarrow.csv as pacsv
import pyarrow.parquet as pq
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from sqlmodel import Session, select

from analysis import ENCOUNTER_COLUMNS, TRIAL_COLUMNS, measure_definitions
from controller.simulate import simulate
from db.models import AuditLog, Event, Participant, Trial
from server.cli import main as cli_main
from server.errors import ConflictError, InvalidInputError, NotFoundError
from server.exports import (
    MESSAGE_DEFINITIONS,
    QUESTIONNAIRE_COLUMNS,
    TRIAL_INDEX_COLUMNS,
    export_questionnaires_csv,
    export_study_bundle,
    export_trajectory,
    export_trial_mcap,
    export_trials_csv,
)
from server.robot.frame_store import read_frames, read_poses
from tests.db.fixtures import BACKENDS, module_database
from tests.server.export_data import FREE_TEXT, NOTE_TEXT, REASON_TEXT, build_study

ACTOR = "experimenter"


@pytest.fixture(scope="module")
def sim_frames():
    frames = []
    trial = simulate("DPL", traversals=6, seed=1, subscribers=[frames.append])
    assert trial.result.status == "completed"
    return frames


@pytest.fixture(scope="module", params=BACKENDS)
def populated(request, tmp_path_factory, sim_frames):
    """One migrated database per backend holding the Study 1 run of ``export_data`` (tests only add audit rows)."""
    engine = module_database(request, tmp_path_factory.mktemp("exports"))
    with Session(engine, expire_on_commit=False) as session:
        data = build_study(engine, session, sim_frames)
    yield engine, data
    engine.dispose()


@pytest.fixture
def session(populated):
    engine, _ = populated
    with Session(engine, expire_on_commit=False) as session:
        yield session


@pytest.fixture
def data(populated):
    return populated[1]


def read_csv(payload: bytes) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(payload.decode("utf-8"))))


def export_bytes(function, *args, **kwargs) -> tuple[bytes, object]:
    sink = io.BytesIO()
    result = function(*args, sink, **kwargs)
    return sink.getvalue(), result


def test_simulated_six_traversal_trial_is_segmented_into_six_encounters(session, data):
    payload, _ = export_bytes(export_trials_csv, session, data.study_id, actor=ACTOR)
    rows = [row for row in read_csv(payload) if row["participant"] == "P001"]
    assert [int(row["order_position"]) for row in rows] == [1, 2, 3, 4, 5]
    first = rows[0]
    assert first["measures_error"] == ""
    assert float(first["n_encounters"]) == 6 and float(first["n_passed"]) == 6
    # R_robot averages the encounters where it is defined; encounters without conflict are counted apart
    averaged, conflict_free = float(first["n_robot_responsibility"]), float(first["n_no_conflict"])
    assert averaged + conflict_free <= 6
    assert (0.0 <= float(first["robot_responsibility"]) <= 1.0) if averaged else first["robot_responsibility"] == ""
    assert float(first["human_aa_m_s2"]) > 0 and float(first["min_separation_overall_m"]) > 0.3
    bundle, _ = export_bytes(export_study_bundle, session, data.study_id, actor=ACTOR, trajectory_formats=())
    with zipfile.ZipFile(io.BytesIO(bundle)) as archive:
        encounters = read_csv(archive.read("encounters.csv"))
    mine = [row for row in encounters if row["trial_id"] == first["trial_id"]]
    assert [int(row["encounter"]) for row in mine] == list(range(6))
    assert all(row["passed"] == "true" for row in mine)
    assert sum(row["no_conflict"] == "true" for row in mine) == conflict_free
    assert list(encounters[0]) == [
        "study",
        "participant",
        "between_level",
        "order_position",
        "condition",
        "trial_id",
    ] + [*ENCOUNTER_COLUMNS, "question_on_screen"]
    assert {row["question_on_screen"] for row in mine} == {""}  # Study 1: no question was ever shown


def test_wide_csv_has_one_row_per_participant_and_condition_with_scores_and_measures(session, data):
    payload, result = export_bytes(export_trials_csv, session, data.study_id, actor=ACTOR)
    rows = read_csv(payload)
    assert [(r["participant"], int(r["order_position"])) for r in rows] == [
        (code, k) for code in ("P001", "P002") for k in range(1, 6)
    ]  # P003 withdrew: never exported
    assert result.trials == 10 and result.participants == ["P001", "P002"]
    for row in rows:
        participant = session.get(Participant, data.codes[row["participant"]])
        k = int(row["order_position"])
        assert row["condition"] == participant.condition_order[k - 1]
        assert row["between_level"] == "" and row["trial_status"] == "completed"
        value = data.scores[(row["participant"], k)]
        assert float(row["rosas_competence"]) == value
        assert float(row["rosas_discomfort"]) == 10 - value
        ticks = [2 * value + i for i in range(6)]
        assert float(row["nasa_tlx_raw_tlx"]) == pytest.approx(sum((t - 1) * 5 for t in ticks) / 6)
        assert float(row["nasa_tlx_mental"]) == ticks[0]
        assert float(row["legibility_L1"]) == 1 + k % 7
        assert float(row["demographics_age"]) == 24 and row["demographics_gender"] == "prefer_not_to_say"
        assert int(row["n_frames"]) == data.recorded[int(row["trial_id"])]
    assert set(TRIAL_COLUMNS) <= set(rows[0])
    # the repeated trial: attempt 2 is the one measured
    repeated = next(r for r in rows if r["participant"] == "P001" and r["order_position"] == "2")
    assert repeated["attempt"] == "2" and int(repeated["trial_id"]) == data.trials["P001"][3]


def test_long_csv_has_every_answered_item(session, data):
    payload, result = export_bytes(export_questionnaires_csv, session, data.study_id, actor=ACTOR)
    rows = read_csv(payload)
    assert list(rows[0]) == [doc.name for doc in QUESTIONNAIRE_COLUMNS]
    per_page = 12 + 6 + 2 + 1  # RoSAS, NASA-TLX, L1/L2, comment
    assert len(rows) == 2 * (5 * per_page + 3) == result.detail["rows"]
    assert {r["participant"] for r in rows} == {"P001", "P002"}
    comment = next(
        r for r in rows if r["item"] == "comment" and r["participant"] == "P002" and r["order_position"] == "3"
    )
    assert comment["value_text"].startswith("COMMENT-P002-3") and comment["item_kind"] == "text"
    competent = next(
        r for r in rows if r["item"] == "competent" and r["participant"] == "P001" and r["order_position"] == "1"
    )
    assert int(competent["value_int"]) == data.scores[("P001", 1)] and competent["value_text"] == ""
    assert 0 <= int(competent["shown_position"]) < 12
    participant = session.get(Participant, data.codes["P001"])
    assert competent["condition"] == participant.condition_order[0]
    gender = next(r for r in rows if r["item"] == "gender")
    assert gender["step"] == "final_questionnaire" and gender["value_text"] == "prefer_not_to_say"


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_trajectory_files_hold_the_recorded_samples_exactly(session, data, tmp_path, fmt):
    trial_id = data.trials["P001"][1]
    path = tmp_path / f"poses.{fmt}"
    result = export_trajectory(session, trial_id, path, actor=ACTOR, fmt=fmt)
    assert path.exists() and not (tmp_path / f"poses.{fmt}.partial").exists()
    table = pacsv.read_csv(path) if fmt == "csv" else pq.read_table(path)
    assert table.column_names == ["t", "agent", "x", "y", "yaw"]
    poses = read_poses(session, trial_id)
    agents = np.array(table.column("agent").to_pylist())
    assert sorted(set(agents)) == sorted(poses)
    for agent, samples in poses.items():
        mine = agents == agent
        got = np.column_stack([table.column(c).to_numpy()[mine] for c in ("t", "x", "y", "yaw")])
        np.testing.assert_array_equal(got, samples)  # shortest-repr CSV floats round-trip exactly
    assert result.filename.endswith(f"_P001_t1_a1_poses.{fmt}") and result.detail["rows"] == table.num_rows

    ticks_path = tmp_path / f"ticks.{fmt}"
    export_trajectory(session, trial_id, ticks_path, actor=ACTOR, fmt=fmt, table="ticks")
    ticks = pacsv.read_csv(ticks_path) if fmt == "csv" else pq.read_table(ticks_path)
    frames = read_frames(session, trial_id)
    assert ticks.column("tick").to_pylist() == [f.tick for f in frames]
    assert ticks.column("cmd_omega").to_pylist() == [f.command.omega for f in frames]
    assert ticks.column("robot_y").to_pylist() == [f.observation.robot.y for f in frames]

    internals_path = tmp_path / f"internals.{fmt}"
    result = export_trajectory(session, trial_id, internals_path, actor=ACTOR, fmt=fmt, table="internals")
    internals = pacsv.read_csv(internals_path) if fmt == "csv" else pq.read_table(internals_path)
    explained = [f for f in frames if f.debug is not None]
    assert result.filename.endswith(f"_internals.{fmt}") and internals.num_rows == len(explained) > 0
    assert internals.column("t").to_pylist() == [f.t for f in explained]
    assert internals.column("phase").to_pylist() == [str(f.debug.phase) for f in explained]
    driving = [k for k, f in enumerate(explained) if f.debug.cost_breakdown]
    assert driving, "the trial has ticks where the controller solved"
    k = driving[len(driving) // 2]
    debug = explained[k].debug
    for term, value in debug.cost_breakdown.items():
        assert internals.column(f"cost_{term}")[k].as_py() == pytest.approx(value)
    assert internals.column("plan_x_0")[k].as_py() == pytest.approx(float(debug.plan[0][0]))
    assert internals.column("rollout_cost_0")[k].as_py() == pytest.approx(float(debug.rollout_costs[0]))
    for g, name in enumerate(debug.intent_names):
        assert internals.column(f"intent_{g}")[k].as_py() == name
        assert internals.column(f"belief_{g}")[k].as_py() == pytest.approx(float(debug.belief[g]))


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def test_mcap_reads_back_into_the_same_poses_with_the_ros2_decoder(session, data, tmp_path):
    trial_id = data.trials["P001"][1]
    path = tmp_path / "trial.mcap"
    result = export_trial_mcap(session, trial_id, path, actor=ACTOR)
    trial = session.get(Trial, trial_id)
    started = trial.started_at.replace(tzinfo=trial.started_at.tzinfo or timezone.utc)
    base = int(round(started.timestamp() * 1e6)) * 1000
    poses = read_poses(session, trial_id)
    frames = read_frames(session, trial_id)
    got: dict[str, list] = {}
    with open(path, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        schemas = {s.name: s.data.decode() for s in summary.schemas.values()}
        assert schemas == MESSAGE_DEFINITIONS
        checked = ["/robot/pose", "/human_1/pose", "/robot/cmd_vel", "/events"]
        for schema, channel, message, decoded in reader.iter_decoded_messages(topics=checked, log_time_order=True):
            got.setdefault(channel.topic, []).append((schema.name, message, decoded))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        topics = {c.topic for c in summary.channels.values()}
    assert set(got) == set(checked) and {"/tf", "/hallway/markers", "/controller/plan"} <= topics
    for agent, topic in (("robot", "/robot/pose"), ("human_1", "/human_1/pose")):
        messages = got[topic]
        assert {name for name, _, _ in messages} == {"geometry_msgs/msg/PoseStamped"}
        xy = np.array([(d.pose.position.x, d.pose.position.y) for _, _, d in messages])
        np.testing.assert_array_equal(xy, poses[agent][:, 1:3])
        yaw = np.array([_yaw(d.pose.orientation) for _, _, d in messages])
        np.testing.assert_allclose(yaw, poses[agent][:, 3], atol=1e-12)
        stamps = np.array([d.header.stamp.sec * 10**9 + d.header.stamp.nanosec for _, _, d in messages])
        np.testing.assert_array_equal(stamps, base + np.round(poses[agent][:, 0] * 1e9).astype(np.int64))
        assert [m.log_time for _, m, _ in messages] == stamps.tolist()
        assert {d.header.frame_id for _, _, d in messages} == {"hallway"}
    commands = [d for _, _, d in got["/robot/cmd_vel"]]
    assert [(c.twist.linear.x, c.twist.angular.z) for c in commands] == [(f.command.v, f.command.omega) for f in frames]
    events = [json.loads(d.data) for _, _, d in got["/events"]]
    stored = session.exec(select(Event).where(Event.trial_id == trial_id).order_by(Event.t, Event.id)).all()
    assert [(e["t"], e["kind"]) for e in events] == [(e.t, e.kind) for e in stored]
    assert any(e["kind"] == "note" and e["payload"]["text"] == NOTE_TEXT for e in events)  # full mode
    assert metadata["hallway_trial"]["participant"] == "P001" and metadata["hallway_trial"]["trial_id"] == str(trial_id)
    assert result.detail["messages"]["/robot/pose"] == poses["robot"].shape[0]


def test_mcap_opens_with_rosbags_as_an_independent_reader(session, data, tmp_path):
    from rosbags.highlevel import AnyReader

    trial_id = data.trials["P002"][2]
    path = tmp_path / "trial.mcap"
    export_trial_mcap(session, trial_id, path, actor=ACTOR)
    poses = read_poses(session, trial_id)
    frames = read_frames(session, trial_id)
    with AnyReader([path]) as reader:
        topics = {c.topic: c.msgtype for c in reader.connections}
        assert (
            topics.items()
            >= {
                "/robot/pose": "geometry_msgs/msg/PoseStamped",
                "/human_1/pose": "geometry_msgs/msg/PoseStamped",
                "/robot/cmd_vel": "geometry_msgs/msg/TwistStamped",
                "/events": "std_msgs/msg/String",
                "/tf": "tf2_msgs/msg/TFMessage",
            }.items()
        )
        human = [c for c in reader.connections if c.topic == "/human_1/pose"]
        xs = [reader.deserialize(raw, conn.msgtype).pose.position.x for conn, _, raw in reader.messages(human)]
        cmd = [c for c in reader.connections if c.topic == "/robot/cmd_vel"]
        vs = [reader.deserialize(raw, conn.msgtype).twist.linear.x for conn, _, raw in reader.messages(cmd)]
        tf = [c for c in reader.connections if c.topic == "/tf"]
        transforms = [
            t for conn, _, raw in reader.messages(tf) for t in reader.deserialize(raw, conn.msgtype).transforms
        ]
        assert len(transforms) == sum(p.shape[0] for p in poses.values())
        assert {(t.header.frame_id, t.child_frame_id) for t in transforms} == {
            ("hallway", "base_link"),
            ("hallway", "human_1"),
        }
    assert xs == poses["human_1"][:, 1].tolist()
    assert vs == [f.command.v for f in frames]


def _texts(archive: zipfile.ZipFile) -> dict[str, str]:
    """Every file of a bundle as text (Parquet decoded to its values, MCAP to its strings)."""
    texts = {}
    for name in archive.namelist():
        raw = archive.read(name)
        if name.endswith(".parquet"):
            texts[name] = json.dumps(pq.read_table(io.BytesIO(raw)).to_pylist(), default=str)
        elif name.endswith(".mcap"):  # the only strings: metadata, topics, frame ids and the events
            reader = make_reader(io.BytesIO(raw), decoder_factories=[DecoderFactory()])
            summary = reader.get_summary()
            parts = [json.dumps(m.metadata) for m in reader.iter_metadata()]
            parts += [c.topic for c in summary.channels.values()]
            parts += [d.data for _, _, _, d in reader.iter_decoded_messages(topics=["/events"])]
            one_pose = next(reader.iter_decoded_messages(topics=["/robot/pose"]))[3]
            parts.append(one_pose.header.frame_id)
            texts[name] = "\n".join(parts)
        else:
            texts[name] = raw.decode("utf-8")
    return texts


def test_publishable_bundle_never_holds_an_opted_out_code_or_any_free_text(session, data):
    payload, result = export_bytes(
        export_study_bundle, session, data.study_id, actor=ACTOR, publishable=True, include_mcap=True
    )
    with zipfile.ZipFile(io.BytesIO(payload)) as archive:
        texts = _texts(archive)
    assert result.participants == ["P001"] and result.publishable
    assert any(name.startswith("mcap/P001_") for name in texts)
    assert json.loads(texts["mcap/foxglove_layout.json"])["layout"]["first"] == "3D!scene"
    for name, content in texts.items():
        assert "P002" not in content, name  # did not opt in
        assert "P003" not in content, name  # withdrawn
        for marker in FREE_TEXT:
            assert marker not in content, (name, marker)
    assert "P001" in texts["trials_wide.csv"] and "P001" in texts["questionnaires_long.csv"]
    readme = texts["README.md"]
    assert "Publishable export" in readme and "did not opt in to data publishing" in readme
    assert "(1 left out)" in readme  # one opted out, one withdrawn
    manifest = json.loads(texts["manifest.json"])
    assert manifest["mode"] == "publishable" and manifest["free_text_included"] is False
    assert manifest["left_out"] == {"withdrawn_or_excluded": 1, "not_opted_in_to_publishing": 1}
    assert not [r for r in read_csv(texts["questionnaires_long.csv"].encode()) if r["item_kind"] == "text"]


def test_full_bundle_documents_every_column_and_keeps_every_recorded_trial(session, data):
    payload, result = export_bytes(export_study_bundle, session, data.study_id, actor=ACTOR)
    with zipfile.ZipFile(io.BytesIO(payload)) as archive:
        names = set(archive.namelist())
        files = {name: archive.read(name) for name in names}
    manifest = json.loads(files["manifest.json"])
    for name, digest in manifest["files"].items():
        assert hashlib.sha256(files[name]).hexdigest() == digest, name
    assert json.loads(files["measure_definitions.json"]) == measure_definitions()
    readme = files["README.md"].decode()
    assert "Full export (not for publication)" in readme
    for table in ("trials_wide.csv", "encounters.csv", "questionnaires_long.csv", "trials.csv"):
        header = read_csv(files[table])[0]
        for column in header:
            assert f"| `{column}` |" in readme, (table, column)
    for name, row in measure_definitions()["encounter_measures"].items():
        assert row["definition"].replace("|", "\\|") in readme, name
    assert "| `d_c` | 0.8 |" in readme
    index = read_csv(files["trials.csv"])
    assert list(index[0]) == [doc.name for doc in TRIAL_INDEX_COLUMNS]
    p001 = [r for r in index if r["participant"] == "P001"]
    assert len(p001) == 7  # practice, five conditions, one superseded attempt
    superseded = next(r for r in p001 if r["superseded"] == "true")
    assert superseded["status"] == "interrupted" and superseded["status_reason"] == REASON_TEXT
    assert superseded["analysed"] == "false" and int(superseded["n_frames"]) == 200
    for row in index:
        for fmt in ("csv", "parquet"):
            assert f"trajectories/{row['poses_file']}_poses.{fmt}" in names
            assert f"trajectories/{row['poses_file']}_ticks.{fmt}" in names
            assert f"trajectories/{row['poses_file']}_internals.{fmt}" in names
    assert not any(name.startswith("mcap/") for name in names)
    assert "P003" not in files["trials_wide.csv"].decode() and "P003" not in files["trials.csv"].decode()
    assert b"COMMENT-P002-1" in files["questionnaires_long.csv"]
    assert result.trials == len(index) == 7 + 6


def test_every_export_is_in_the_audit_log(session, data, tmp_path):
    trial_id = data.trials["P002"][1]
    outputs = {
        "questionnaires_csv": lambda p: export_questionnaires_csv(session, data.study_id, p, actor="alice"),
        "trials_csv": lambda p: export_trials_csv(session, data.study_id, p, actor="alice", publishable=True),
        "trajectory_parquet": lambda p: export_trajectory(session, trial_id, p, actor="alice"),
        "trajectory_csv": lambda p: export_trajectory(session, trial_id, p, actor="alice", fmt="csv"),
        "mcap": lambda p: export_trial_mcap(session, trial_id, p, actor="alice"),
        "bundle": lambda p: export_study_bundle(session, data.study_id, p, actor="alice", trajectory_formats=()),
    }
    for kind, run in outputs.items():
        path = tmp_path / kind
        result = run(path)
        entry = session.get(AuditLog, result.audit_id)
        assert (entry.action, entry.actor, entry.detail["kind"]) == ("export", "alice", kind)
        assert entry.detail["sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()
        assert entry.detail["size"] == path.stat().st_size
        assert entry.entity == ("trial" if kind in ("trajectory_parquet", "trajectory_csv", "mcap") else "study")
    publishable = session.exec(select(AuditLog).where(AuditLog.action == "export")).all()
    assert any(
        e.detail["kind"] == "trials_csv" and e.detail["publishable"] and e.detail["participants"] == ["P001"]
        for e in publishable
    )


def test_bad_requests_are_refused_naming_the_problem(session, data, tmp_path):
    trial_id = data.trials["P001"][1]
    with pytest.raises(InvalidInputError, match="fmt"):
        export_trajectory(session, trial_id, tmp_path / "x", actor=ACTOR, fmt="xlsx")
    with pytest.raises(InvalidInputError, match="table"):
        export_trajectory(session, trial_id, tmp_path / "x", actor=ACTOR, table="rollouts")
    with pytest.raises(InvalidInputError, match="actor"):
        export_trials_csv(session, data.study_id, tmp_path / "x", actor=" ")
    with pytest.raises(InvalidInputError, match="dest"):
        export_trials_csv(session, data.study_id, tmp_path, actor=ACTOR)
    with pytest.raises(InvalidInputError, match="trajectory_formats"):
        export_study_bundle(session, data.study_id, tmp_path / "b.zip", actor=ACTOR, trajectory_formats=("hdf5",))
    with pytest.raises(NotFoundError, match="study 9999"):
        export_questionnaires_csv(session, 9999, tmp_path / "x", actor=ACTOR)
    with pytest.raises(NotFoundError, match="trial 9999"):
        export_trial_mcap(session, 9999, tmp_path / "x", actor=ACTOR)
    with pytest.raises(ConflictError, match="P003 is withdrawn"):
        export_trial_mcap(session, data.trials["P003"][1], tmp_path / "x", actor=ACTOR)
    with pytest.raises(ConflictError, match="P002 did not opt in"):
        export_trajectory(session, data.trials["P002"][1], tmp_path / "x", actor=ACTOR, publishable=True)
    assert not list(tmp_path.iterdir())  # nothing half-written
    assert session.exec(select(AuditLog).where(AuditLog.actor == " ")).all() == []


def test_hallway_export_command_writes_and_reports(populated, data, tmp_path, capsys):
    engine, _ = populated
    url = engine.url.render_as_string(hide_password=False)
    out = tmp_path / "bundle.zip"
    code = cli_main(
        [
            "export",
            "bundle",
            "--database-url",
            url,
            "--study",
            str(data.study_id),
            "--out",
            str(out),
            "--publishable",
            "--formats",
            "parquet",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert str(out) in printed and "publishable" in printed and "1 participants" in printed
    with zipfile.ZipFile(out) as archive:
        assert "README.md" in archive.namelist()
        assert not [n for n in archive.namelist() if n.endswith("_poses.csv")]
    assert (
        cli_main(
            [
                "export",
                "mcap",
                "--database-url",
                url,
                "--trial",
                str(data.trials["P001"][1]),
                "--out",
                str(tmp_path / "t.mcap"),
            ]
        )
        == 0
    )
    assert (tmp_path / "t.mcap").stat().st_size > 0
    assert (
        cli_main(
            [
                "export",
                "trials",
                "--database-url",
                url,
                "--study",
                "Study 1: intent representation",
                "--out",
                str(tmp_path / "w.csv"),
            ]
        )
        == 0
    )
    assert len(read_csv((tmp_path / "w.csv").read_bytes())) == 10
    assert (
        cli_main(
            ["export", "questionnaires", "--database-url", url, "--study", "9999", "--out", str(tmp_path / "q.csv")]
        )
        == 1
    )
    assert "study 9999 does not exist" in capsys.readouterr().err


def test_between_subjects_level_and_quiz_scores_reach_the_wide_table(session):
    from server.study import participants as enrolment
    from server.study import (
        present_questionnaire,
        submit_questionnaire,
    )
    from server.study.presets import STUDY_2, with_post_trial_quiz
    from server.study.studies import create_study
    from tests.server.export_data import post_trial_page
    from tests.server.factories import run_trial, through_instructions

    study = create_study(session, with_post_trial_quiz(STUDY_2), actor=ACTOR)
    participant = enrolment.enrol_participant(session, study.id, {"between_level": "distraction"}, actor=ACTOR)
    through_instructions(session, study, participant.id)
    for _ in range(2):  # practice, then trial 1 (no frames recorded for either)
        run_trial(session, participant.id)
    page = present_questionnaire(session, participant.id, actor=ACTOR)
    answers = post_trial_page(participant.code, 1, 4) | {
        "distraction_quiz_a": {"q1": "clock", "q2": "dark", "q3": "month"}
    }
    submit_questionnaire(session, participant.id, page.step, answers, actor="tablet")
    payload, _ = export_bytes(export_trials_csv, session, study.id, actor=ACTOR)
    rows = read_csv(payload)
    assert len(rows) == 1  # trials 2 and 3 were never run
    row = rows[0]
    assert row["between_level"] == "distraction" and row["condition"] == participant.condition_order[0]
    assert float(row["distraction_quiz_a_correct"]) == 2
    assert row["distraction_quiz_b_correct"] == "" and row["demographics_age"] == ""
    assert row["measures_error"] == "no frames were recorded" and row["human_aa_m_s2"] == ""
    assert float(row["rosas_competence"]) == 4
