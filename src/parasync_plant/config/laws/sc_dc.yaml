controller: {ros__parameters: {law: sc_dc}}
