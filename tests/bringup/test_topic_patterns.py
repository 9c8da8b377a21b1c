"""Topic patterns made from hetform_agent.topics: each matches its topics for any id, and nothing else."""
from __future__ import annotations

from hetform_agent.topics import CLOCK_TOPIC, motion_topic, relative_pose_topic, status_topic
from hetform_bringup.topic_patterns import I, J, topic_pattern


def test_a_pattern_matches_its_topic_for_any_id_and_groups_the_ids_in_name_order():
    pattern = topic_pattern(relative_pose_topic(I, J))
    assert pattern.match(relative_pose_topic(3, 12)).groups() == ("3", "12")
    assert pattern.match(relative_pose_topic(0, 1)).groups() == ("0", "1")
    assert pattern.match("/agent_3/neighbors/agent_x/relative_pose") is None
    assert pattern.match(relative_pose_topic(3, 12) + "/x") is None
    assert pattern.match("x" + relative_pose_topic(3, 12)) is None


def test_several_topics_make_one_pattern_and_fixed_names_match_only_themselves():
    pattern = topic_pattern(motion_topic(I), status_topic(I), CLOCK_TOPIC)
    assert all(pattern.match(t) for t in (motion_topic(7), status_topic(0), CLOCK_TOPIC))
    assert not any(pattern.match(t) for t in ("/clock2", "/agent_7/cmd", "/agent_/motion", "/sim/ground_truth"))
