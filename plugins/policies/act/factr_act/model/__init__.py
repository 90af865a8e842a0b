"""The policy network: transformer, force encoder, the ACT model."""
