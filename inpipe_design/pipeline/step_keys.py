"""The config keys of the steps whose modules load heavy libraries: the step registry reads them without importing
those modules (``pipeline.design``). Each step module re-exports its own constant under the same name."""

from __future__ import annotations

__all__ = ["DYNAMICS_CONFIG_KEYS", "SIMULATE_CONFIG_KEYS", "REGION_CONFIG_KEYS", "NETWORK_CONFIG_KEYS"]

DYNAMICS_CONFIG_KEYS = ("pipe", "robot", "spring", "motor", "dynamics")

SIMULATE_CONFIG_KEYS = ("control", "sensors", "scenarios", "criteria", "simulation", "pipe", "flow", "drag", "motor",
                        "robot")

REGION_CONFIG_KEYS = ("control", "sensors", "criteria", "simulation", "pipe", "flow", "drag", "motor", "robot",
                      "region", "scenarios")

NETWORK_CONFIG_KEYS = ("mission", "flow", "drag", "pipe", "robot", "spring", "motor", "battery")
