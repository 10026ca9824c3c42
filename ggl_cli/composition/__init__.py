"""Composition (CONTRACT.md "Composition"): shots, insets and overlays drawn over the frame."""
