"""Benchmarks: each prints a markdown table of targets beside measured figures."""
