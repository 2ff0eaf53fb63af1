"""Machinery shared by this package's algorithms (like ``sb3_contrib.common``)."""
