"""Vision encoders: the plain-torch ViT (`vit`) and an optional timm wrapper (`timm`)."""
