a: [1, 2]
b: {c: 1}
name: ~
dds: 5
