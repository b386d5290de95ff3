"""Readers and writers: VRPLIB and Solomon instances, VROOM JSON problems and answers, the
TSPTW benchmark layout, ``.sol`` files.

Every reader reports a problem as :class:`~hqts.base.errors.InputError` naming the file, the
1-based line and the field; every writer replaces its file atomically (:mod:`hqts.base.atomic`).
"""

from hqts.io.instance import InstanceFormat, detect_format, read_instance, write_instance
from hqts.io.solution import SolutionFile, read_solution, write_solution
from hqts.io.tsptw import looks_like_tsptw, read_tsptw
from hqts.io.vroom import VroomProblem, read_vroom, read_vroom_solution, vroom_solution, write_vroom

__all__ = [
    "InstanceFormat",
    "SolutionFile",
    "VroomProblem",
    "detect_format",
    "looks_like_tsptw",
    "read_instance",
    "read_solution",
    "read_tsptw",
    "read_vroom",
    "read_vroom_solution",
    "vroom_solution",
    "write_instance",
    "write_solution",
    "write_vroom",
]
