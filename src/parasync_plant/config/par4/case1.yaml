# Case study 1 (001 Section 4.3): the robot operates normally, α = diag(1, 1, 1, 1).
/**: {ros__parameters: {scenario: case1}}
