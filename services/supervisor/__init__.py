"""The execution supervisor: the router, process supervision and the system state."""
