"""Studies built on many runs: sweeps (and their worker pool), stability scans, predictions, targets, benchmarks."""
