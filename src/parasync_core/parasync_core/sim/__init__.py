"""The simulation: plant, cabinet, servo loop, reference, in-process runner and batches, all as kernels."""
