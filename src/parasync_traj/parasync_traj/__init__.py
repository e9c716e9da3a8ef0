"""ParaSync trajectory node."""
