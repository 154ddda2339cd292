"""mpteleop: assistive teleoperation of mobile robots through motion primitives.

Sub-packages (lower ones never import higher ones):

``actions`` → ``primitives`` → ``lwpr`` → ``intent`` → ``assist`` → ``vehicles`` →
``operators`` → ``scenarios`` / ``metrics`` → ``study`` → ``cli``.
"""

__version__ = "0.1.0"
