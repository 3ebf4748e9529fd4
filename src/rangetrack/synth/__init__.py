"""Synthetic depth sequences with ground truth: motion, body surface, renderer, sensor models."""
