"""The `factr` command line."""
