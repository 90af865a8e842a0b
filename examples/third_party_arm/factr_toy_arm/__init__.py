"""Example third-party factr plugin."""
