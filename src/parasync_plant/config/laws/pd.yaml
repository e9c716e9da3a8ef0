controller: {ros__parameters: {law: pd}}
