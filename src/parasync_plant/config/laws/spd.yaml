controller: {ros__parameters: {law: spd}}
