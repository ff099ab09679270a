"""The buses, LCM and CAN (its modules: docs/design.md, "The tools' packages")."""
