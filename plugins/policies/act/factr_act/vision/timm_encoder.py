"""A timm model as the vision encoder. timm is optional: importing this module fails with a clear fix when it
is missing, and nothing is ever downloaded (``pretrained=False``; weights come from a local file)."""

from __future__ import annotations

from torch import nn

from factr_act.config import TimmEncoderConfig
from factr_api.errors import FactrError
from factr_api.interfaces import VisionEncoder


class TimmEncoder(nn.Module, VisionEncoder):
    type_name = "timm"
    Config = TimmEncoderConfig
    patch = 16

    def __init__(self, config: TimmEncoderConfig):
        super().__init__()
        try:
            import timm
        except ImportError:
            raise FactrError(
                "vision.type 'timm' needs timm: pip install 'factr-act[timm]' (or use type 'vit')") from None
        self.config = config
        self.model = timm.create_model(
            config.model_name, pretrained=False, num_classes=0, img_size=config.image_size
        )
        if config.pretrained is not None:
            from factr_act.vision.checkpoint import read_state_dict

            state = read_state_dict(config.pretrained)
            result = self.model.load_state_dict(state, strict=False)
            if result.missing_keys:
                raise FactrError(
                    f"vision.pretrained: {config.pretrained} does not fit timm model '{config.model_name}': "
                    f"{len(result.missing_keys)} weights missing, e.g. {result.missing_keys[:3]}")
        self._dim = int(self.model.num_features)
        self._prefix = int(getattr(self.model, "num_prefix_tokens", 1))
        if config.freeze:
            for p in self.parameters():
                p.requires_grad_(False)

    @property
    def embed_dim(self) -> int:
        return self._dim

    def num_tokens(self, height: int, width: int) -> int:
        return 1 if self.config.tokens == "cls" else (height // self.patch) * (width // self.patch)

    def forward(self, images):
        x = self.model.forward_features(images)
        return x[:, :1] if self.config.tokens == "cls" else x[:, self._prefix:]
