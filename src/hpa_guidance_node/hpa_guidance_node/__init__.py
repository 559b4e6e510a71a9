"""Guidance node: passive velocity field control and obstacle potential fields."""
