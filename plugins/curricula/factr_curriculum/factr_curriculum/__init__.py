"""FACTR's curriculum: operators that degrade the visual input with a scale sigma, and schedulers that give sigma.

Importing this package (or its `plugin` / `config` / `scale` modules) does not import torch; the operators in
`factr_curriculum.operators` do.
"""

__version__ = "0.1.0"
