a: 1.5
b: 0x10
name: 1e999
dds: {domain_id: -1, peers: [1, -2, nan]}
