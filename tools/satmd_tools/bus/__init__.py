"""The buses, LCM and CAN (the modules: satmd_tools/__init__.py and tools/README.md)."""
