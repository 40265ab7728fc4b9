"""Shared library of the HRI services: bus, XML codec, message models, configuration."""
