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


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {n}")
    return n
