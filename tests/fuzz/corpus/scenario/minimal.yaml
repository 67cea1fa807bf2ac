name: m
emitters: [{x_m: 300, y_m: 200}]
