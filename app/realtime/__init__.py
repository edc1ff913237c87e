"""The real-time side: the session runner that steps one world per tab, and its drivers
(autopilot, Compare H). No viser, no rerun."""
