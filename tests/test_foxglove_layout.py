"""The Foxglove layout shipped for InK traces (docs/foxglove/ink-layout.json): every panel placed,
every topic a channel the traces have, every plotted field a field of that channel's message with
values in a golden trace (BWTS's belief-set size, its expected cost, the episodes' samples)."""

import json
import re
from pathlib import Path

from ink.trace import BY_CHANNEL, read_trace
from ink.trace.messages import VISUAL_CHANNELS

ROOT = Path(__file__).resolve().parents[1]
LAYOUT = json.loads((ROOT / "docs" / "foxglove" / "ink-layout.json").read_text())


def leaves(node):
    if isinstance(node, str):
        return [node]
    return leaves(node["first"]) + leaves(node["second"])


def test_every_panel_is_placed_once():
    placed = leaves(LAYOUT["layout"])
    assert len(placed) == len(set(placed)) and set(placed) == set(LAYOUT["configById"])
    assert {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"} <= set(LAYOUT)


def test_every_topic_and_plotted_field_is_in_the_traces():
    trace = read_trace(ROOT / "tests" / "data" / "golden" / "pointenv-bwts-w3.mcap")
    raw = {cfg["topicPath"] for cfg in LAYOUT["configById"].values() if "topicPath" in cfg}
    assert raw == set(BY_CHANNEL)  # each channel's raw messages, no more
    drawn = ({cfg["imageMode"]["imageTopic"] for cfg in LAYOUT["configById"].values() if "imageMode" in cfg}
             | {t for cfg in LAYOUT["configById"].values() for t in cfg.get("topics", {})}
             | {cfg["topicToRender"] for cfg in LAYOUT["configById"].values() if "topicToRender" in cfg})
    assert drawn == {"/viz/map", "/viz/scene", "/viz/body", "/viz/pose", "/viz/events"} and drawn <= set(VISUAL_CHANNELS)
    plotted = [p["value"] for cfg in LAYOUT["configById"].values() for p in cfg.get("paths", [])]
    assert plotted
    for path in plotted:
        topic, filt, field = re.fullmatch(r"(/[a-z/]+)(\{[^}]*\})?\.([a-z_]+)", path).groups()
        msg_type = BY_CHANNEL[topic]
        assert field in msg_type.__struct_fields__, path
        messages = trace.on(topic)
        if filt:  # a filter on a field's value: that field exists and the value occurs
            key, value = re.fullmatch(r'\{([a-z_]+)=="([a-z_]+)"\}', filt).groups()
            assert key in msg_type.__struct_fields__
            messages = [m for m in messages if getattr(m, key) == value]
        assert any(getattr(m, field) is not None for m in messages), f"{path}: no value in the golden BWTS trace"
