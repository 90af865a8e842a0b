"""factr-act: the ACT policy of the FACTR paper (ViT vision tokens + a force token), its trainer and inference.

Importing this package is cheap (no torch): the config classes live in `factr_act.config`; torch code is in the
submodules the registry imports lazily.
"""
