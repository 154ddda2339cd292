"""The 3-D walking biped whose walking steps are the motion primitives.

A 3-D walking biped (Unitree G1 legs, pinocchio) whose walking steps are the motion
primitives: hybrid dynamics, HZD control, Poincaré-map heading control and gait library.

Needs the ``humanoid`` extra (``pin``, ``example-robot-data``).
"""
