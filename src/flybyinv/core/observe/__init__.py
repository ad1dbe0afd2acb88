"""Kernels of the observe stage: plain float64 arrays in SI, no objects."""
