"""The progress line of `avalon sim` says what it measures: the current mark and the distance
to it, and the distance to the finish; the summary keeps the states for the manoeuvres."""

from __future__ import annotations

import math

from avalon_msgs.msg import MissionStatus
from avalon_tools.nodes.progress import RunSummary, progress_text


def status(**kw) -> MissionStatus:
    m = MissionStatus(state=MissionStatus.STATE_SAILING, waypoint_count=4, waypoint_name="M2")
    for k, v in kw.items():
        setattr(m, k, v)
    return m


def test_progress_names_the_mark_and_both_distances():
    text = progress_text(status(waypoint_index=1, distance=312.4, distance_to_go=1480.2))
    assert text == "mark 2/4 M2: 312 m, finish 1480 m"
    assert progress_text(status(waypoint_index=0, distance=math.nan, distance_to_go=math.nan)).endswith(
        ": ? m, finish ? m"
    )
    done = progress_text(status(state=MissionStatus.STATE_HOLDING, waypoint_index=3, marks_reached=4))
    assert done == "finished (holding), 4 marks"
    assert progress_text(None) == "no route yet"


def test_summary_track_holds_the_states_in_order():
    s = RunSummary()
    s.states += [(0.0, 1.0, 2.0, 0.1, 2.0, 4.7, 6.0), (0.1, 1.2, 2.0, 0.1, 2.0, 4.7, 6.0)]
    tr = s.track()
    assert list(tr.t) == [0.0, 0.1] and list(tr.x) == [1.0, 1.2] and list(tr.tws) == [6.0, 6.0]
    assert len(RunSummary().track().t) == 0
