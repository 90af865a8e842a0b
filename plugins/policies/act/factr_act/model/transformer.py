"""ACT-style encoder-decoder (post-norm, as DETR/ACT) whose decoder returns its cross-attention weights.

The cross-attention is computed explicitly (softmax of scaled dot products) so every decoder layer can hand
back its weights (B, heads, queries, memory tokens); `split_attention` turns them into the paper's α_V / α_F.
"""

from __future__ import annotations

import math
from typing import Optional

import torch
import torch.nn.functional as F
from torch import nn


def sincos_1d(length: int, dim: int) -> torch.Tensor:
    """(length, dim) fixed sin-cos positions (Transformer / ACT style)."""
    half = dim // 2
    omega = 1.0 / (10000 ** (torch.arange(half, dtype=torch.float64) / max(half, 1)))
    angles = torch.arange(length, dtype=torch.float64)[:, None] * omega[None]
    out = torch.zeros(length, dim, dtype=torch.float64)
    out[:, 0 : 2 * half : 2] = torch.sin(angles)
    out[:, 1 : 2 * half : 2] = torch.cos(angles)
    return out.float()


class MultiHeadAttention(nn.Module):
    """Attention that can return its per-head weights (B, H, Lq, Lk)."""

    def __init__(self, dim: int, heads: int, dropout: float):
        super().__init__()
        self.heads = heads
        self.q = nn.Linear(dim, dim)
        self.k = nn.Linear(dim, dim)
        self.v = nn.Linear(dim, dim)
        self.out = nn.Linear(dim, dim)
        self.dropout = dropout

    def _split(self, x):
        b, n, d = x.shape
        return x.reshape(b, n, self.heads, d // self.heads).transpose(1, 2)

    def forward(self, query, key, value, need_weights: bool = False):
        q, k, v = self._split(self.q(query)), self._split(self.k(key)), self._split(self.v(value))
        drop = self.dropout if self.training else 0.0
        if need_weights:
            weights = torch.softmax((q @ k.transpose(-2, -1)) / math.sqrt(q.shape[-1]), dim=-1)
            out = F.dropout(weights, drop, self.training) @ v
        else:
            weights = None
            out = F.scaled_dot_product_attention(q, k, v, dropout_p=drop)
        b, h, n, dh = out.shape
        return self.out(out.transpose(1, 2).reshape(b, n, h * dh)), weights


class FeedForward(nn.Module):
    def __init__(self, dim: int, hidden: int, dropout: float):
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.fc2 = nn.Linear(hidden, dim)
        self.drop = nn.Dropout(dropout)

    def forward(self, x):
        return self.fc2(self.drop(F.relu(self.fc1(x))))


class AdaLayerNorm(nn.Module):
    """LayerNorm whose scale and shift come from a conditioning vector (DiT's adaLN), zero-initialised so the
    layer starts as a plain LayerNorm. Used for the appendix's AdaNorm baseline (conditioned on force)."""

    def __init__(self, dim: int):
        super().__init__()
        self.norm = nn.LayerNorm(dim, elementwise_affine=False)
        self.modulation = nn.Linear(dim, 2 * dim)
        nn.init.zeros_(self.modulation.weight)
        nn.init.zeros_(self.modulation.bias)

    def forward(self, x, cond):
        scale, shift = self.modulation(cond).unsqueeze(1).chunk(2, dim=-1)
        return self.norm(x) * (1 + scale) + shift


class EncoderLayer(nn.Module):
    def __init__(self, dim: int, heads: int, ff: int, dropout: float):
        super().__init__()
        self.attn = MultiHeadAttention(dim, heads, dropout)
        self.ff = FeedForward(dim, ff, dropout)
        self.norm1, self.norm2 = nn.LayerNorm(dim), nn.LayerNorm(dim)
        self.drop = nn.Dropout(dropout)

    def forward(self, x, pos):
        qk = x + pos
        x = self.norm1(x + self.drop(self.attn(qk, qk, x)[0]))
        return self.norm2(x + self.drop(self.ff(x)))


class DecoderLayer(nn.Module):
    def __init__(self, dim: int, heads: int, ff: int, dropout: float, adanorm: bool):
        super().__init__()
        self.self_attn = MultiHeadAttention(dim, heads, dropout)
        self.cross_attn = MultiHeadAttention(dim, heads, dropout)
        self.ff = FeedForward(dim, ff, dropout)
        make = AdaLayerNorm if adanorm else nn.LayerNorm
        self.norm1, self.norm2, self.norm3 = make(dim), make(dim), make(dim)
        self.adanorm = adanorm
        self.drop = nn.Dropout(dropout)

    def _norm(self, norm, x, cond):
        return norm(x, cond) if self.adanorm else norm(x)

    def forward(self, tgt, memory, query_pos, memory_pos, cond=None):
        q = tgt + query_pos
        tgt = self._norm(self.norm1, tgt + self.drop(self.self_attn(q, q, tgt)[0]), cond)
        out, weights = self.cross_attn(tgt + query_pos, memory + memory_pos, memory, need_weights=True)
        tgt = self._norm(self.norm2, tgt + self.drop(out), cond)
        tgt = self._norm(self.norm3, tgt + self.drop(self.ff(tgt)), cond)
        return tgt, weights


class ActTransformer(nn.Module):
    """Memory tokens (B, M, d) and k learned action queries -> decoded action tokens (B, k, d) plus the
    cross-attention weights of every decoder layer (list of (B, heads, k, M))."""

    def __init__(self, dim: int, heads: int, enc_layers: int, dec_layers: int, ff: int, dropout: float,
                 chunk: int, adanorm: bool = False):
        super().__init__()
        self.encoder = nn.ModuleList(EncoderLayer(dim, heads, ff, dropout) for _ in range(enc_layers))
        self.decoder = nn.ModuleList(DecoderLayer(dim, heads, ff, dropout, adanorm) for _ in range(dec_layers))
        self.queries = nn.Embedding(chunk, dim)
        self.register_buffer("query_pos", sincos_1d(chunk, dim), persistent=False)

    def forward(self, memory, memory_pos, cond: Optional[torch.Tensor] = None):
        for layer in self.encoder:
            memory = layer(memory, memory_pos)
        b = memory.shape[0]
        query_pos = (self.queries.weight + self.query_pos).unsqueeze(0).expand(b, -1, -1)
        tgt = torch.zeros_like(query_pos)
        attention = []
        for layer in self.decoder:
            tgt, weights = layer(tgt, memory, query_pos, memory_pos, cond)
            attention.append(weights)
        return tgt, attention


def split_attention(weights: torch.Tensor, segments: dict[str, slice]) -> dict[str, torch.Tensor]:
    """α per segment of the memory: weights (B, H, Q, M) averaged over heads and queries, summed over the
    segment's tokens -> {name: (B,)}. The segments partition the memory, so the values sum to 1."""
    mean = weights.float().mean(dim=(1, 2))
    return {name: mean[:, part].sum(dim=-1) for name, part in segments.items()}
