"""The Par4-like 4-DOF parallel robot of Tran et al., Machines 2023, 11, 831 (seed 001)."""
