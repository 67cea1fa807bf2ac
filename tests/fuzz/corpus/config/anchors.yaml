base: &b {a: 1, b: 2}
dds: *b
items: [*b, *b]
