"""Reasoning over demonstrations: recordings, attributes, C4.5, segments, knowledge."""
