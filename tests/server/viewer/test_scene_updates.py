"""What a tick puts on the wire: an unchanged tick sends nothing, a changed one sends what changed, and a value
that changes back is sent again (the scene's own skip-unchanged check never hides a change)."""

from __future__ import annotations

import asyncio

import numpy as np

from server.viewer import TrialScene
from server.viewer.scene import decision_text
from tests.server.viewer.viser_client import HeadlessViser, creates


def _pair(track) -> tuple[int, int]:
    """Two driving ticks where the robot moved and the chosen intent differs."""
    ticks = [i for i, d in enumerate(track.debug) if d is not None and d.g_star is not None and d.belief.size]
    for i in ticks:
        for j in ticks:
            if track.debug[i].g_star != track.debug[j].g_star and abs(track.robot[i, 1] - track.robot[j, 1]) > 0.2:
                return i, j
    raise AssertionError("no two ticks with different chosen intents")


def _between(messages: list[dict], first: str, last: str) -> list[dict]:
    names = [m.get("name") for m in messages]
    span = messages[names.index(first) + 1 : names.index(last)]
    return [m for m in span if not str(m.get("name")).startswith("/mark/")]


def _robot_positions(messages: list[dict]) -> list[tuple[float, ...]]:
    return [tuple(m["position"]) for m in messages if m["type"] == "SetPositionMessage" and m["name"] == "/robot"]


def _updates(messages: list[dict], name: str, field: str) -> list:
    return [
        m["updates"][field]
        for m in messages
        if m["type"] == "SceneNodeUpdateMessage" and m["name"] == name and field in m["updates"]
    ]


def test_unchanged_tick_sends_nothing_and_changes_always_reach_the_client(viser_server, dpl_trial):
    track = dpl_trial.track
    i, j = _pair(track)
    a, b = track.snapshot(i), track.snapshot(j)
    scene = TrialScene(viser_server.scene, dpl_trial.info, human_ids=track.human_ids)

    async def scenario() -> list[dict]:
        client = await HeadlessViser.open(f"ws://127.0.0.1:{viser_server.get_port()}")
        for k, snap in enumerate((a, a, b, a)):
            with viser_server.atomic():
                scene.show(snap)
            viser_server.scene.add_frame(f"/mark/{k}", show_axes=False)
            await client.until(creates(f"/mark/{k}"))
        await client.close()
        return client.messages

    messages = asyncio.run(scenario())
    unchanged = _between(messages, "/mark/0", "/mark/1")
    changed = _between(messages, "/mark/1", "/mark/2")
    back = _between(messages, "/mark/2", "/mark/3")
    assert unchanged == [] and len(changed) > 0

    assert np.allclose(_robot_positions(changed), [(b.robot[0], b.robot[1], 0.0)])
    assert _updates(changed, "/robot/labels/decision", "text") == [decision_text(b.debug)]
    chosen = b.debug.intent_names[b.debug.g_star]
    assert _updates(changed, f"/intents/{chosen}", "color") == [list(scene.palette.g_star)]

    assert np.allclose(_robot_positions(back), [(a.robot[0], a.robot[1], 0.0)])
    assert _updates(back, "/robot/labels/decision", "text") == [decision_text(a.debug)]
    assert _updates(back, f"/intents/{chosen}", "color") == [list(scene.palette.intent)]
    assert np.allclose(scene.robot["frame"].position, (a.robot[0], a.robot[1], 0.0))


def test_labels_ride_on_the_robot_frame(viser_server, dpl_trial):
    scene = TrialScene(viser_server.scene, dpl_trial.info, root="/live")
    robot = scene.robot["frame"].name
    for label in (scene.label, scene.estop):
        assert label.name.startswith(f"{robot}/")
        assert np.allclose(label.position, (0.0, 0.0, 1.6))  # straight above the robot's origin at any yaw
