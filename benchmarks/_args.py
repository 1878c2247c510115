"""Argument types shared by the benchmark and study scripts (``type=`` of argparse options,
so a bad value ends the script with argparse's usage message naming the option)."""

from __future__ import annotations

import argparse


def numbers(kind=float):
    """A comma-separated list of ``kind`` (float or int): ``"100,150"`` -> [100.0, 150.0]."""

    def parse(text: str) -> list:
        try:
            return [kind(x) for x in text.split(",")]
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be comma-separated {kind.__name__}s, got {text!r}") from None

    return parse


def _int_at_least(low: int):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be an integer >= {low}, got {text!r}") from None
        if n < low:
            raise argparse.ArgumentTypeError(f"must be an integer >= {low}, got {n}")
        return n

    return parse


positive_int = _int_at_least(1)
positive_int.__doc__ = "An integer >= 1."
nonnegative_int = _int_at_least(0)
nonnegative_int.__doc__ = "An integer >= 0 (e.g. a seed)."


def section_configs(text: str) -> list:
    """Comma-separated ``NxK`` pairs (sections x refine, each >= 1): ``"10x8,12x6"`` ->
    [(10, 8), (12, 6)]."""
    out = []
    for item in text.split(","):
        parts = item.strip().lower().split("x")
        try:
            n, k = (int(x) for x in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"must be comma-separated SECTIONSxREFINE pairs such as 12x6, got {text!r}"
            ) from None
        if n < 1 or k < 1:
            raise argparse.ArgumentTypeError(
                f"sections and refine must be integers >= 1, got {item.strip()!r}")
        out.append((n, k))
    return out
