aircraft: [{id: 40, autopilot: can}]
