duration_s: 0
aircraft: [{id: 0}]
