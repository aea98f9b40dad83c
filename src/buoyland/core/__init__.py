"""Foundations every stage stands on: random streams, files, threads, the jit cache, frames."""
