"""The live driving window: a person drives the teleoperation loop with a gamepad.

:mod:`~mpteleop.app.snapshot` holds what is shown as plain data, :mod:`~mpteleop.app.render`
draws it (pygame-ce, imported when used).
"""
