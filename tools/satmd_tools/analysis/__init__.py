"""A run's data and what is computed from it (its modules: docs/design.md, "The tools'
packages", and the table in tools/README.md).
"""
