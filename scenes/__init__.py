"""The world: devices, tasks and metrics, presets, hand models, the world step."""
