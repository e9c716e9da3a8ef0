"""ParaSync plant node."""
