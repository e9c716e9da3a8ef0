# Case study 3: loss of efficiency of the motors during the run (eq. 9's α), applied by the cabinet at sim time.
# The α matrices of Section 4.2 are used as printed: t = 10 s α = diag(0.85, 1, 1, 1); t = 15 s
# diag(0.85, 0.75, 0.8, 1); t = 30 s diag(0.85, 0.75, 0.8, 0.75). The text disagrees with them (at 15 s it names
# only motor 2 and at 30 s it says motor 4 loses 30 %): README "Paper gaps".
/**: {ros__parameters: {scenario: case3}}
plant:
  ros__parameters:
    faults:
      names: [motor1_85, motor2_75, motor3_80, motor4_75]
      motor1_85: {kind: efficiency, start: 10.0, motors: [1], value: 0.85}
      motor2_75: {kind: efficiency, start: 15.0, motors: [2], value: 0.75}
      motor3_80: {kind: efficiency, start: 15.0, motors: [3], value: 0.8}
      motor4_75: {kind: efficiency, start: 30.0, motors: [4], value: 0.75}
