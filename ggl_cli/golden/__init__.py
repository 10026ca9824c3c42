"""Golden-image testing: compare renders with reference images, reports, the pytest plugin."""
