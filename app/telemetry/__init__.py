"""rerun: recordings and live streams (Contract 3), their layout, viewers and review."""
