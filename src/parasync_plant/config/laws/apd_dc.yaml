controller: {ros__parameters: {law: apd_dc}}
