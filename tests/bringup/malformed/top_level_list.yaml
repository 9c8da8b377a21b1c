# expect: must be a mapping, got a list
- vehicles
- agents
