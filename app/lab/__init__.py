"""The lab: the paper's experiments with virtual participants, sweeps, statistics, figures."""
