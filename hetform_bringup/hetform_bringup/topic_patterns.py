"""Regular expressions of the graph's topic names, built from :mod:`hetform_agent.topics`.

The tools that read a bag (``report``, ``latency``) recognise a topic by its name. Their
patterns are made here from the same functions that name the topics, so a renamed topic cannot
leave a tool matching the old spelling: a topic is named with placeholder ids, and each
placeholder becomes a group that matches any id.
"""
from __future__ import annotations

import re

I = 990_001
"""Placeholder of the first agent id in a topic name (the observer of a link topic)."""
J = 990_002
"""Placeholder of the second agent id (the target of a link topic)."""


def topic_pattern(*topics: str) -> re.Pattern[str]:
    """A regex matching any of ``topics`` whole, with each placeholder id matching any id.

    :param topics: topic names made with :data:`I` and :data:`J`, e.g. ``relative_pose_topic(I, J)``.
    :returns: the compiled pattern; its groups are the ids, in the order the names hold them.
    """
    texts = [re.escape(t).replace(str(I), r"(\d+)").replace(str(J), r"(\d+)") for t in topics]
    return re.compile("^(?:" + "|".join(texts) + ")$")
