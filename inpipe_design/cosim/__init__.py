"""MuJoCo co-simulation (docs/cosim.md).

mjcf: the MJCF model; loop: the MuJoCo engine under the shared controller; run: both engines over the simulate
step's scenarios.
"""
