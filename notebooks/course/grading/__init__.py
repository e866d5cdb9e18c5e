"""Instructor-only grading of the P3R course (not part of p3rlib, not in the hand-out).

:mod:`grading.nbgrader_hooks` holds the preprocessors that nbgrader_config.py adds
to ``nbgrader autograde``; :mod:`grading.judge` computes each test cell's points
from the source notebook's hidden tests, in a process of its own, with the
student's functions run by :mod:`grading.runner` in another fresh process;
:mod:`grading.policy` lists the library routines each assignment forbids;
:mod:`grading.scan` flags submissions for the instructor; :mod:`grading.collect`
repairs submissions before grading.
"""
