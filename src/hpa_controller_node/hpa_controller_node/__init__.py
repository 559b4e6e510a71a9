"""Controller node: virtual-coordination passivity-based control of the HPA."""
