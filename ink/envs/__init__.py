"""Environments: the symbolic grid and (later) the continuous mazes, all with the gymnasium API."""
