"""What the programs say about their parameters (the modules: satmd_tools/__init__.py)."""
