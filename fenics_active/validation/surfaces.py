"""Geometry cases: curvature of meshed surfaces against the exact values."""
