"""ParaSync controller node."""
