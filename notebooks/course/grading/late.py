"""The course's late-submission rule (``nbgrader_config.py`` sets it).

A submission whose ``timestamp.txt`` is after the assignment's due date (``python
course.py duedate ...``) loses :data:`PER_DAY` of its score for each started day
late, down to zero.

Examples
--------
>>> rule = LatePenalty()
>>> rule.late_submission_penalty("alice", 8.0, 3600.0)   # an hour late: 10 % of 8
0.8
>>> rule.late_submission_penalty("bob", 8.0, 11 * 86400.0)
8.0
"""

from __future__ import annotations

import math

from nbgrader.plugins import LateSubmissionPlugin

#: the share of the score lost per started day late
PER_DAY = 0.1


class LatePenalty(LateSubmissionPlugin):
    """``PER_DAY`` of the score per started day late (timestamp.txt against the due date)."""

    def late_submission_penalty(self, student_id: str, score: float,
                                total_seconds_late: float) -> float | None:
        if total_seconds_late <= 0:
            return None
        days = math.ceil(total_seconds_late / 86400.0)
        return round(min(score, score * PER_DAY * days), 6)
