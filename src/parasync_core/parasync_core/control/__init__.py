"""Synchronization controllers composed from shared parts (error shaping, feedback, compensation)."""
