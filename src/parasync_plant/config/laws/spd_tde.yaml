controller: {ros__parameters: {law: spd_tde}}
