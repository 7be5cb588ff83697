"""Base accelerometer and clinometer acquisition with moving-average filtering (thesis section 6.3)."""
