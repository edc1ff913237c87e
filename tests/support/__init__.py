"""Helpers the tests share: no tests here (benchmarks import none of it)."""
