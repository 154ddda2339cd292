"""Session logs: one MCAP file per session with ROS 2 typed, timestamped channels.

:class:`SessionLogWriter` writes a session incrementally (as ``<file>.partial``, renamed
when closed; a crash loses at most the last second); :func:`read_session` reads it back
into arrays (:class:`SessionLog`), a truncated file up to its last complete record.
The channel layout is in :mod:`mpteleop.logs.writer`.
Needs PyPI ``mcap`` and ``mcap-ros2-support`` (``pip install 'mpteleop[live]'``).
"""

from mpteleop.logs.reader import LogError, SessionLog, TruncatedLogWarning, read_session
from mpteleop.logs.writer import FORMAT, PARTIAL_SUFFIX, SessionLogWriter, partial_path

__all__ = [
    "FORMAT",
    "LogError",
    "PARTIAL_SUFFIX",
    "SessionLog",
    "SessionLogWriter",
    "TruncatedLogWarning",
    "partial_path",
    "read_session",
]
