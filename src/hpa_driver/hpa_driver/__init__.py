"""The hardware driver template: ``hpa-driver`` and the adapter a lab writes (docs/driver.md)."""
