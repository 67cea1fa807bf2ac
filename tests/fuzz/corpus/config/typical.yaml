a: 3
b: 2.5
name: x
dds:
  domain_id: 7
  peers: [a, b]
  x: {y: {z: 1}}
items:
  - {a: 1, name: one}
  - {a: -2, b: .inf}
mission: {anything: [1, 2, {deep: true}]}
