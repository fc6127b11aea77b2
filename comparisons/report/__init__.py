"""Presentation: HTML rendering and figures; reads results, decides nothing."""
