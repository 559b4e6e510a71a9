"""hpa-driver-check: the conformance checker of a driver against the suite's contract."""
