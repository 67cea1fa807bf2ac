link: {model: disc, radius_m: 400}
physics: {dt_s: 0.001}
mission: {x: 1}
planner: [1]
