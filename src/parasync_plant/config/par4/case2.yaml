# Case study 2: a 2 kg load at the platform, α = I. The controller's nominal model keeps payload 0 (a modelling
# error for the TDE to absorb; the eq. 25 check uses the nominal model).
/**: {ros__parameters: {scenario: case2}}
plant: {ros__parameters: {body: {payload: 2.0}}}
