"""What the programs say about their parameters (its modules: docs/design.md)."""
