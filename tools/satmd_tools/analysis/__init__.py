"""A run's data and what is computed from it (the modules: satmd_tools/__init__.py and the
table in tools/README.md).
"""
